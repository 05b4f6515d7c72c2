"""Golden vectors: inputs and the model's outputs, for users' own test benches."""

import numpy as np

from fxshade.model import evaluate
# Moved to fxshade.sim.files, which owns how every command writes; importable here as before.
from fxshade.sim.files import atomic_files, atomic_write

__all__ = ["random_inputs", "exhaustive_count", "exhaustive_bytes", "exhaustive_blocks",
           "exhaustive_inputs", "golden_blocks", "write_csv", "write_hex", "hex_lines",
           "atomic_files", "atomic_write"]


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


def _n_codes(config):
    if config.n_const is not None:
        return np.array([config.n_const], dtype=np.int64)
    return config.n.codes()


def exhaustive_count(config):
    """The number of ``(cos, n)`` pairs of :func:`exhaustive_blocks`."""
    n_count = 1 if config.n_const is not None else config.n.max_code - config.n.min_code + 1
    return (config.cos.max_code - config.cos.min_code + 1) * n_count


def _decimal_width(fmt):
    return max(len(str(fmt.min_code)), len(str(fmt.max_code)))


def exhaustive_bytes(config, fmt):
    """An upper bound of the bytes that :func:`write_csv` (``fmt="csv"``) or
    :func:`write_hex` (``fmt="hex"``, the three files together) write for every input."""
    if fmt == "csv":
        row = (_decimal_width(config.cos) + _decimal_width(config.n)
               + _decimal_width(config.out.fmt) + 3)
        return len("cos_code,n_code,y_code\n") + exhaustive_count(config) * row
    if fmt == "hex":
        row = sum(-(-f.word_bits // 4) + 1 for f in (config.cos, config.n, config.out.fmt))
        return exhaustive_count(config) * row
    raise ValueError(f"fmt must be 'csv' or 'hex', not {fmt!r}")


def exhaustive_blocks(config, rows=1 << 20):
    """Every cos code times every n code (or ``n_const``), cos varying fastest, as ``(cos, n)``
    blocks of at most ``max(rows, 1)`` pairs, so that memory stays bounded whatever the
    widths: a block holds whole rows of cos codes when they fit, else part of one row."""
    if isinstance(rows, bool) or not isinstance(rows, int) or rows < 1:
        raise ValueError(f"rows must be an int >= 1, not {rows!r}")
    n_codes = _n_codes(config)
    low, high = config.cos.min_code, config.cos.max_code
    cos_count = high - low + 1
    if cos_count <= rows:
        cos_codes = np.arange(low, high + 1, dtype=np.int64)
        per_block = rows // cos_count
        for start in range(0, len(n_codes), per_block):
            block = n_codes[start:start + per_block]
            yield np.tile(cos_codes, len(block)), np.repeat(block, cos_count)
        return
    for n_code in n_codes.tolist():
        for start in range(low, high + 1, rows):
            cos = np.arange(start, min(start + rows, high + 1), dtype=np.int64)
            yield cos, np.full(len(cos), n_code, dtype=np.int64)


def exhaustive_inputs(config):
    """Every cos code times every n code (or ``n_const``), cos varying fastest."""
    cos, n = zip(*exhaustive_blocks(config))
    return np.concatenate(cos), np.concatenate(n)


def golden_blocks(config, blocks):
    """``(cos, n, y)`` for each ``(cos, n)`` block, ``y`` the model's outputs."""
    for cos, n in blocks:
        yield cos, n, evaluate(cos, n, config)


def write_csv(path, blocks, *, flag="--output"):
    """Write ``cos_code,n_code,y_code`` rows of signed decimal integers from ``(cos, n, y)``
    blocks. Returns the number of rows."""
    rows = 0
    with atomic_files([path], flag=flag) as (file,):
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


def write_hex(stem, blocks, config, *, flag="--output"):
    """Write ``$readmemh`` files ``STEM_cos.hex``, ``STEM_n.hex`` and ``STEM_y.hex`` from
    ``(cos, n, y)`` blocks: one word a line, in two's complement of the port's width.

    Returns ``(paths, rows)``.
    """
    paths = [f"{stem}_{name}.hex" for name in ("cos", "n", "y")]
    formats = (config.cos, config.n, config.out.fmt)
    rows = 0
    with atomic_files(paths, flag=flag) as files:
        for block in blocks:
            for file, codes, fmt in zip(files, block, formats):
                file.write(hex_lines(codes, fmt.word_bits))
            rows += len(block[0])
    return paths, rows
