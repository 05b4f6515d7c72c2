"""Golden vectors: inputs and the model's outputs, for users' own test benches."""

import contextlib
import os
import tempfile

import numpy as np

from fxshade.model import evaluate
from fxshade.model.inputs import exhaustive_cos_n_blocks, random_cos_n

__all__ = ["random_inputs", "exhaustive_blocks", "exhaustive_inputs", "golden_blocks",
           "write_csv", "write_hex", "hex_lines", "atomic_files", "atomic_write"]


def random_inputs(config, count, seed):
    """``count`` random (cos, n) code pairs, reproducible from ``seed``: most of them where
    the lobe is lit (:func:`fxshade.model.inputs.random_cos_n`)."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, not {seed!r}")
    return random_cos_n(config.cos, config.n, count, seed, exponent=config.exponent,
                        n_const=config.n_const)


def exhaustive_blocks(config, rows=1 << 20):
    """Every cos code times every n code (or ``n_const``), cos varying fastest, as ``(cos, n)``
    blocks of whole rows of about ``rows`` pairs, so that memory stays bounded."""
    return exhaustive_cos_n_blocks(config.cos, config.n, rows, n_const=config.n_const)


def exhaustive_inputs(config):
    """Every cos code times every n code (or ``n_const``), cos varying fastest."""
    cos, n = zip(*exhaustive_blocks(config))
    return np.concatenate(cos), np.concatenate(n)


def golden_blocks(config, blocks):
    """``(cos, n, y)`` for each ``(cos, n)`` block, ``y`` the model's outputs."""
    for cos, n in blocks:
        yield cos, n, evaluate(cos, n, config)


@contextlib.contextmanager
def atomic_files(paths, *, make_folder=False, name="--output"):
    """Text files that appear under ``paths`` only if the block completes: each is written
    as a temporary file in its folder and renamed at the end, so nothing half-written is left.

    With ``make_folder``, missing folders are created; otherwise they raise a ValueError
    naming ``name``.
    """
    temporaries, files = [], []
    try:
        for path in paths:
            folder = os.path.dirname(os.path.abspath(path))
            if make_folder:
                os.makedirs(folder, exist_ok=True)
            elif not os.path.isdir(folder):
                raise ValueError(f"{name}: the folder of {path!r} does not exist")
            handle, temporary = tempfile.mkstemp(dir=folder, prefix=".fxshade-", suffix=".tmp")
            temporaries.append(temporary)
            files.append(os.fdopen(handle, "w", encoding="ascii", newline="\n"))
        yield files
        for file in files:
            file.close()
        for temporary, path in zip(temporaries, paths):
            os.replace(temporary, path)
        temporaries = []
    finally:
        for file in files:
            file.close()
        for temporary in temporaries:
            os.unlink(temporary)


def atomic_write(path, write, *, make_folder=False, name="--output"):
    """Write one text file through :func:`atomic_files`; ``write(file)`` fills it."""
    with atomic_files([path], make_folder=make_folder, name=name) as (file,):
        write(file)


def write_csv(path, blocks):
    """Write ``cos_code,n_code,y_code`` rows of signed decimal integers from ``(cos, n, y)``
    blocks. Returns the number of rows."""
    rows = 0
    with atomic_files([path]) as (file,):
        file.write("cos_code,n_code,y_code\n")
        for cos, n, y in blocks:
            # Formatting Python ints is four times as fast as np.savetxt.
            file.write("".join(f"{c},{k},{v}\n"
                               for c, k, v in zip(cos.tolist(), n.tolist(), y.tolist())))
            rows += len(y)
    return rows


def hex_lines(codes, bits):
    """``$readmemh`` text: one code a line, in ``bits``-bit two's complement hex digits."""
    digits = -(-bits // 4)
    mask = (1 << bits) - 1
    return "".join(f"{int(code) & mask:0{digits}x}\n" for code in codes)


def write_hex(stem, blocks, config):
    """Write ``$readmemh`` files ``STEM_cos.hex``, ``STEM_n.hex`` and ``STEM_y.hex`` from
    ``(cos, n, y)`` blocks: one word a line, in two's complement of the port's width.

    Returns ``(paths, rows)``.
    """
    paths = [f"{stem}_{name}.hex" for name in ("cos", "n", "y")]
    formats = (config.cos, config.n, config.out.fmt)
    rows = 0
    with atomic_files(paths) as files:
        for block in blocks:
            for file, codes, fmt in zip(files, block, formats):
                file.write(hex_lines(codes, fmt.word_bits))
            rows += len(block[0])
    return paths, rows
