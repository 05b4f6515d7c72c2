"""Golden vectors: inputs and the model's outputs, for users' own test benches."""

import numpy as np

from fxshade.model import evaluate
from fxshade.model.inputs import exhaustive_cos_n_blocks, random_cos_n
# Moved to fxshade.sim.files, which owns how every command writes; importable here as before.
from fxshade.sim.files import atomic_files, atomic_write

__all__ = ["random_inputs", "exhaustive_count", "exhaustive_bytes", "exhaustive_blocks",
           "exhaustive_inputs", "golden_blocks", "write_csv", "write_hex", "hex_lines",
           "atomic_files", "atomic_write", "write_unit_csv", "unit_golden_blocks"]


def random_inputs(config, count, seed):
    """``count`` random (cos, n) code pairs, reproducible from ``seed``: most of them where
    the lobe is lit (:func:`fxshade.model.inputs.random_cos_n`)."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, not {seed!r}")
    return random_cos_n(config.cos, config.n, count, seed, exponent=config.exponent,
                        n_const=config.n_const)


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
    return exhaustive_cos_n_blocks(config.cos, config.n, rows, n_const=config.n_const)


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


def unit_golden_blocks(unit, blocks):
    """``(inputs, outputs)`` for each ``{field: codes}`` block of any unit, the outputs from
    its model."""
    for inputs in blocks:
        yield inputs, unit.evaluate(inputs)


def write_unit_csv(path, unit, blocks, *, flag="--output"):
    """Write the golden vectors of any unit as CSV: a header of the Verilog port names of
    every input and output field (``in_<field>``, ``out_<field>``, codes as signed decimal
    integers; the sidecar's ``formats`` give their meaning), then one row a vector, from
    ``(inputs, outputs)`` blocks. Returns the number of rows."""
    in_fields, out_fields = list(unit.input_formats), list(unit.output_formats)
    rows = 0
    with atomic_files([path], flag=flag) as (file,):
        file.write(",".join([f"in_{f}" for f in in_fields] + [f"out_{f}" for f in out_fields])
                   + "\n")
        for inputs, outputs in blocks:
            columns = [inputs[f].tolist() for f in in_fields] + \
                [outputs[f].tolist() for f in out_fields]
            file.write("".join(",".join(map(str, row)) + "\n" for row in zip(*columns)))
            rows += len(columns[0])
    return rows

