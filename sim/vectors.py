"""Golden vectors: inputs and the model's outputs, for users' own test benches."""

import os
import tempfile

import numpy as np

from fxshade.model import DatapathConfig, evaluate

__all__ = ["random_inputs", "exhaustive_inputs", "write_csv", "write_hex", "atomic_write"]


def random_inputs(config, count, seed):
    """``count`` random (cos, n) code pairs, reproducible from ``seed``.

    An eighth of the cos codes are uniform over the whole format (most of them clamp), three
    eighths uniform over [0, 1.0], and half fall where the lobe is lit (``(1 - c) n < g``), so
    that the interesting region is well covered. n codes are uniform over the format, or
    ``n_const``.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, not {seed!r}")
    rng = np.random.default_rng(seed)
    if config.n_const is not None:
        n = np.full(count, config.n_const, dtype=np.int64)
    else:
        n = rng.integers(0, config.n.max_code, size=count, endpoint=True)
    one = config.cos.one
    kind = rng.integers(0, 8, size=count)
    anywhere = rng.integers(config.cos.min_code, config.cos.max_code, size=count, endpoint=True)
    unit = rng.integers(0, one, size=count, endpoint=True)
    # (1 - c) n < g  <=>  d < g / n: d uniform in [0, g 2**cos_frac / n].
    n_value = np.maximum(config.n.to_float(n), config.n.lsb)
    d_max = np.minimum(one, np.floor(config.exponent * one / n_value)).astype(np.int64)
    lit = one - (rng.random(count) * (d_max + 1)).astype(np.int64).clip(0, one)
    cos = np.where(kind == 0, anywhere, np.where(kind < 4, unit, lit))
    return cos.astype(np.int64), n


def exhaustive_inputs(config):
    """Every cos code times every n code (or ``n_const``), cos varying fastest."""
    n_codes = (np.array([config.n_const]) if config.n_const is not None
               else config.n.codes())
    cos_codes = config.cos.codes()
    return np.tile(cos_codes, len(n_codes)), np.repeat(n_codes, len(cos_codes))


def atomic_write(path, write, *, make_folder=False, name="--output"):
    """Write through a temporary file in the same folder: nothing half-written is left.

    ``write(file)`` fills the text file. With ``make_folder``, a missing folder is created;
    otherwise it raises a ValueError naming ``name``.
    """
    folder = os.path.dirname(os.path.abspath(path))
    if make_folder:
        os.makedirs(folder, exist_ok=True)
    elif not os.path.isdir(folder):
        raise ValueError(f"{name}: the folder of {path!r} does not exist")
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=".fxshade-", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="ascii", newline="\n") as file:
            write(file)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


_BLOCK = 1 << 18


def write_csv(path, cos, n, y):
    """Write ``cos_code,n_code,y_code`` rows of signed decimal integers."""
    def write(file):
        file.write("cos_code,n_code,y_code\n")
        for start in range(0, len(cos), _BLOCK):
            block = np.stack([cos[start:start + _BLOCK], n[start:start + _BLOCK],
                              y[start:start + _BLOCK]], axis=1)
            np.savetxt(file, block, fmt="%d", delimiter=",")
    atomic_write(path, write)


def _hex_lines(codes, fmt):
    digits = -(-fmt.word_bits // 4)
    mask = (1 << fmt.word_bits) - 1
    return "".join(f"{int(code) & mask:0{digits}x}\n" for code in codes)


def write_hex(stem, cos, n, y, config):
    """Write ``$readmemh`` files ``STEM_cos.hex``, ``STEM_n.hex`` and ``STEM_y.hex``.

    One word a line, in two's complement of the port's width. Returns the paths written.
    """
    paths = []
    columns = [("cos", cos, config.cos), ("n", n, config.n), ("y", y, config.out.fmt)]
    for name, codes, fmt in columns:
        path = f"{stem}_{name}.hex"

        def write(file, codes=codes, fmt=fmt):
            for start in range(0, len(codes), _BLOCK):
                file.write(_hex_lines(codes[start:start + _BLOCK], fmt))
        atomic_write(path, write)
        paths.append(path)
    return paths


def golden(config, cos, n):
    """The model's outputs for the inputs."""
    return evaluate(cos, n, config if config is not None else DatapathConfig())
