"""The fragment-lighting unit and its stages as stream pipelines, bit-exact to
:mod:`fxshade.model.lighting` and :mod:`fxshade.model.rsqrt`.

Each stage is a datapath function on a :class:`~fxshade.hdl.pipe.Pipe` (``*_datapath``), built
alone by the stage's component (:class:`RsqrtUnit`, :class:`DotUnit`, :class:`CombineUnit`) or
inside :class:`LightingUnit`, which composes them with the lobe
(:func:`~fxshade.hdl.lobe.lobe_datapath`) in one pipeline under one stall: one fragment per
clock. The lights are parallel lanes: their dot products, scalings and lobes run in the same
columns.

Every multiplication is a record of the configuration's inventory
(:meth:`fxshade.model.lighting.LightingConfig.multiplications`), built by
:func:`~fxshade.hdl.dsp.build_product` as the pipeline's multiplier mapping calls for; the
colour products are fabric rows on every target. The pipeline must have
``registers="every"``: a register column follows every group of products.
"""

import numpy as np
from amaranth.hdl import C, Cat, Instance, Module, Mux, Signal, unsigned
from amaranth.lib import data, memory, stream, wiring
from amaranth.lib.wiring import In, Out

from fxshade.model.lighting import CHANNELS, LightingConfig, lighting_fields
from fxshade.model.rsqrt import RsqrtConfig, reduce
from fxshade.model.targets import memory_attributes

from .dsp import build_product, product_latency
from .fixed import carry_add, name_unused, narrow, select, shape_of
from .lobe import columns as lobe_columns, lobe_datapath
from .pipe import build_stream
from .stall import stall_latency

__all__ = ["LightingUnit", "RsqrtUnit", "DotUnit", "CombineUnit", "rsqrt_datapath",
           "dots_datapath", "combine_datapath", "products", "lighting_latency", "rsqrt_latency",
           "dot_latency", "combine_latency", "stage_latency"]

_AXES = ("x", "y", "z")


# Shared structure.

def products(m, pipe, live, requests, pipeline, *, behavioural_dsp=False, name, settle=False):
    """Several multiplications side by side, then their register columns.

    Parameters
    ----------
    live : dict
        Values registered alongside, returned with the products added.
    requests : dict
        ``{key: (spec, a, b)}``: the record, the operands (``b`` None for a constant).
    settle : bool
        With ``pipeline.split_adders``, whose DSP products end in their high half's carry
        chain, one column more that registers the products, for a consumer that starts with
        a carry chain of its own.

    Returns
    -------
    dict
        ``live`` after :func:`group_latency` columns, with ``key: product`` for every
        request; the products that take fewer columns than the slowest wait in registers.
    """
    built = {key: build_product(m, spec, a, b, mapping=pipeline.multiplier, enable=pipe.enable,
                                behavioural=behavioural_dsp, split_adders=pipeline.split_adders,
                                name=spec.name)
             for key, (spec, a, b) in requests.items()}
    records = [spec for spec, _, _ in requests.values()]
    columns = group_latency(records, pipeline)
    live = dict(live)
    for index in range(columns):
        for key, (value, latency) in built.items():
            if latency == index:
                live[key] = value
        live = pipe.register(live, f"{name}{index}" if columns > 1 else name)
    # The products that end in a register of their own on the last column.
    live.update({key: value for key, (value, latency) in built.items() if latency == columns})
    assert set(requests) <= set(live), sorted(set(requests) - set(live))
    if group_latency(records, pipeline, settle=settle) > columns:
        live = pipe.register(live, f"{name}_settled")
    return live


def group_latency(specs, pipeline, *, settle=False):
    """The columns of :func:`products` for the records ``specs``: the slowest product's
    latency (a DSP multiplier's or a fabric product's ends in a register), at least one
    column (for a combinational product), and one more to ``settle`` with split adders."""
    columns = max(1, max(product_latency(spec, pipeline) for spec in specs))
    return columns + bool(settle and pipeline.split_adders)


def _magnitude(value):
    """``(|value|, negative)`` of a signed value, the magnitude unsigned and as wide."""
    negative = value[-1]
    return narrow(Mux(negative, -value, value).as_unsigned(), len(value)), negative


def _align(m, value, from_frac, to_frac, width, name):
    """Unsigned ``value`` from ``from_frac`` to ``to_frac`` fraction bits, truncated or shifted
    left exactly, as ``width`` bits (the caller guarantees the range); the dropped bits are
    named unused."""
    if from_frac < to_frac:
        return narrow(value << (to_frac - from_frac), width)
    drop = from_frac - to_frac
    if drop:
        name_unused(m, value[:drop], f"{name}_low")
    if len(value) > drop + width:
        name_unused(m, value[drop + width:], f"{name}_high")
    return narrow(value[drop:], width)


def _round_shift(m, value, shift, width, name, *, carry=None):
    """``(value + carry + 2**(shift - 1)) >> shift`` of an unsigned value and an optional
    one-bit ``carry``, by one carry chain, as ``width`` bits (the caller guarantees the range);
    the dropped bits are named unused."""
    half = 1 << (shift - 1) if shift > 0 else 0
    if carry is not None:
        total = carry_add(m, value, C(half, len(value)), carry, f"{name}_sum")
    else:
        total = value + half if half else value
    if shift <= 0:
        return narrow(total << -shift, width)
    name_unused(m, total[:shift], name)
    if len(total) > shift + width:
        name_unused(m, total[shift + width:], f"{name}_high")
    return narrow(total[shift:], width)


def _specs(inventory):
    return {mul.name: mul for mul in inventory}


# The rsqrt.

#: Index bits of the first level of a table built from LUTs (:func:`_logic_table`): one LUT4
#: per output bit; every later level chooses among 4 by 2 bits, one LUT4 level and a PFUMX on
#: ECP5 (among 8 took four LUT levels, 5.5 ns in nextpnr).
_TABLE_FIRST_BITS, _TABLE_LEVEL_BITS = 4, 2


def _table_levels(table_bits):
    """Register columns of :func:`_logic_table` for ``table_bits`` index bits."""
    rest = max(0, table_bits - _TABLE_FIRST_BITS)
    return 1 + -(-rest // _TABLE_LEVEL_BITS)


def _table_in_logic(pipeline):
    return memory_attributes(pipeline.multiplier, "rom").get("rom_style") == "logic"


def rsqrt_latency(config, pipeline):
    """Columns of :func:`rsqrt_datapath`: the reduction's comparisons and its choice, the
    table (a block RAM's read and its output register, or the levels of a table in LUTs), and
    per step three groups of products, ``h``, and the new ``y`` in two (the sum and the
    difference, then the choice)."""
    specs = _specs(config.multiplications())
    columns = 2 + (_table_levels(config.table_bits) if _table_in_logic(pipeline) else 2)
    for step in range(len(config.steps)):
        columns += sum(group_latency([specs[f"rsqrt{step}_{part}"]], pipeline,
                                     settle=part != "square")
                       for part in ("square", "m", "h")) + 3
    return columns


def rsqrt_datapath(m, pipe, config, x, pipeline, *, behavioural_dsp=False, live=None):
    """Build ``rsqrt(x) ~ y 2**-e`` (:func:`fxshade.model.rsqrt.rsqrt_evaluate`) on ``pipe``.

    Returns ``(y, e, live)``: the mantissa (codes of ``config.y_format``), the shift (a signed
    value of ``config.shift_format``), registers of the last column, and ``live`` (values
    registered alongside) after the columns. Codes outside ``[x_min, x_max]`` are clamped
    into it (the model refuses them).
    """
    specs = _specs(config.multiplications())
    live = dict(live or {})
    frac = config.x.frac_bits
    # Range reduction: e the largest shift with 2 x >= 4**e, and m = x 4**-e, exact, of x
    # clamped into range. The comparisons first, one column: the clamp's two carry chains,
    # and the shifts' thresholds, powers of two, which are OR trees of x's high bits.
    thresholds = {shift: frac + 2 * shift - 1 for shift in config.shifts[1:]}
    x = narrow(x, config.x.word_bits)
    # The clamp's comparisons as the borrows of subtractions, one carry chain each (Yosys
    # makes a comparison with a constant a LUT tree, four levels deep for 32 bits).
    wide = Cat(x, C(0, 1))
    flags = {}
    for flag, difference in (("below", wide - config.x_min_code),
                             ("over", C(config.x_max_code, len(wide)) - wide)):
        name_unused(m, difference[:-1], f"rsqrt_{flag}_difference")
        flags[flag] = difference[-1]
    flags.update({f"above{index}": x[bit:].any()
                  for index, bit in enumerate(thresholds.values())})
    live = pipe.register({**live, "x": x, **flags}, "rsqrt_range")
    x, below, over = live.pop("x"), live.pop("below"), live.pop("over")
    above = [live.pop(f"above{index}") for index in range(len(thresholds))]

    e_shape = shape_of(config.shift_format)
    m_width = config.m_format.word_bits
    e = C(config.shift_min, e_shape)
    m_value = narrow(x << (config.m_frac - frac - 2 * config.shift_min), m_width)
    for shift, flag in zip(thresholds, above):
        e = Mux(flag, C(shift, e_shape), e)
        m_value = Mux(flag, narrow(x << (config.m_frac - frac - 2 * shift), m_width), m_value)
    # The clamped codes' (e, m), constants, as the model reduces them.
    clamped_e, clamped_m = reduce(np.array([config.x_max_code, config.x_min_code]), config)
    for flag, e_code, m_code in zip((over, below), clamped_e.tolist(), clamped_m.tolist()):
        e = Mux(flag, C(e_code, e_shape), e)
        m_value = Mux(flag, C(m_code, m_width), m_value)
    live = pipe.register({**live, "e": e, "m": m_value}, "rsqrt_reduce")
    index_shift = config.m_frac + 1 - config.table_bits
    if index_shift:
        name_unused(m, live["m"][:index_shift], "rsqrt_index")
    if _table_in_logic(pipeline):
        live = _logic_table(m, pipe, config, live["m"][index_shift:], live,
                            lut4=not behavioural_dsp)
    else:
        # The seed table: a ROM whose read register is the next column's.
        rom = memory.Memory(shape=unsigned(config.table_format.word_bits),
                            depth=2 ** config.table_bits, init=list(config.table))
        m.submodules.rsqrt_table = rom
        port = rom.read_port(domain="sync")
        m.d.comb += [port.addr.eq(live["m"][index_shift:]), port.en.eq(pipe.enable)]
        live = pipe.register(live, "rsqrt_seed")
        # The block RAM's output, unregistered, takes 5.6 ns from the clock (nextpnr, ECP5):
        # a column of its own before the first product.
        live = pipe.register({**live, "y": port.data}, "rsqrt_seed_out")
    y_frac = config.table_frac
    for step, frac in enumerate(config.steps):
        name = f"rsqrt{step}"
        y = live["y"]
        live = products(m, pipe, live, {"y2": (specs[f"{name}_square"], y, y)}, pipeline,
                        behavioural_dsp=behavioural_dsp, name=f"{name}_square")
        m_t = _align(m, live["m"], config.m_frac, frac, 1 + frac, f"{name}_m")
        y2_t = _align(m, live.pop("y2"), 2 * y_frac, frac, 2 + frac, f"{name}_y2")
        live = products(m, pipe, live, {"p": (specs[f"{name}_m"], m_t, y2_t)}, pipeline,
                        behavioural_dsp=behavioural_dsp, name=f"{name}_m", settle=True)
        product = live.pop("p")
        name_unused(m, product[:frac], f"{name}_p")
        # h = 1 - p is small: its proven bound gives its width, so it is exact modulo
        # 2**h_bits, and so is -h: both from the product's low h_bits bits, each by a carry
        # chain of its own, and h's sign chooses |h|, registered with the sign, so that the
        # DSP operand comes from a register.
        h_bits = config.h_bits[step]
        low = product[frac:frac + h_bits]
        if len(product) > frac + h_bits:
            name_unused(m, product[frac + h_bits:], f"{name}_p_high")
        one = (1 << frac) % (1 << h_bits)
        if one:
            h_wide, minus_h_wide = C(one, h_bits) - low, low - C(one, h_bits)
            name_unused(m, Cat(h_wide[h_bits:], minus_h_wide[h_bits:]), f"{name}_h_wrap")
            h, minus_h = h_wide[:h_bits], minus_h_wide[:h_bits]
            h_negative = h[-1]
        else:
            # 1 is 0 modulo 2**h_bits: -h is the low bits themselves, and h < 0 where they
            # are positive (h = 0 takes either sign).
            h_wide = -low.as_signed()
            h, minus_h = h_wide[:h_bits], low
            name_unused(m, h_wide[h_bits:], f"{name}_h_wrap")
            h_negative = ~low[-1]
        h_magnitude = Mux(h_negative, minus_h, h)
        name_unused(m, h_magnitude[h_bits - 1:], f"{name}_h_magnitude")
        live = pipe.register({**live, "h_magnitude": h_magnitude[:h_bits - 1],
                              "h_negative": h_negative}, f"{name}_h")
        h_magnitude = live.pop("h_magnitude")
        live = products(m, pipe, live, {"yh": (specs[f"{name}_h"], live["y"], h_magnitude)},
                        pipeline, behavioural_dsp=behavioural_dsp, name=f"{name}_yh",
                        settle=True)
        # y' = y + y h / 2, rounded to nearest at the step's bits: the sum and the difference,
        # a carry chain each, in one column, and h's sign chooses in the next, so that no
        # path has a carry chain and a choice after it.
        yh = live.pop("yh")
        base = (live.pop("y") << (frac + 1)) + (1 << y_frac)
        totals = {}
        for key, total in (("y_plus", base + yh), ("y_minus", base - yh)):
            name_unused(m, total[:y_frac + 1], f"{name}_{key}_round")
            totals[key] = narrow(total[y_frac + 1:], 1 + frac)
        live = pipe.register({**live, **totals}, f"{name}_y_sums")
        live["y"] = Mux(live.pop("h_negative"), live.pop("y_minus"), live.pop("y_plus"))
        live = pipe.register(live, f"{name}_y")
        y_frac = frac
    live.pop("m")
    return live.pop("y"), live.pop("e"), live


def _logic_table(m, pipe, config, index, live, *, lut4=False):
    """The seed table in LUTs, pipelined: the first column holds, for every value of the
    index's high bits, the entry its low :data:`_TABLE_FIRST_BITS` bits choose (one LUT4 per
    bit), and each later column chooses one of 4 by the next 2 high bits, until ``y`` is
    left. Returns ``live`` with ``"y"`` added, after :func:`_table_levels` columns.

    With ``lut4`` the first column's bits are ECP5 ``LUT4`` instances: synthesis otherwise
    shares logic between the rows' functions of the same four bits, three or four LUTs deep.
    """
    width = config.table_format.word_bits
    table = list(config.table)
    first = min(_TABLE_FIRST_BITS, config.table_bits)
    low, high = index[:first], index[first:]
    if lut4 and first == 4:
        rows = [_lut4_row(m, table[start:start + 16], low, width, f"rsqrt_seed_row{start >> 4}")
                for start in range(0, len(table), 16)]
    else:
        rows = [select([C(value, width) for value in table[start:start + (1 << first)]], low)
                for start in range(0, len(table), 1 << first)]
    level = 0
    while True:
        columns = {f"t{i}": row for i, row in enumerate(rows)}
        if len(rows) == 1:
            return {**pipe.register({**live, "y": rows[0]}, f"rsqrt_seed{level}")}
        registered = pipe.register({**live, **columns, "high": high}, f"rsqrt_seed{level}")
        live = {key: value for key, value in registered.items()
                if not key.startswith("t") and key != "high"}
        rows = [registered[f"t{i}"] for i in range(len(rows))]
        high = registered["high"]
        bits = min(_TABLE_LEVEL_BITS, len(high))
        choice, high = high[:bits], high[bits:]
        rows = [select(rows[start:start + (1 << bits)], choice)
                for start in range(0, len(rows), 1 << bits)]
        level += 1


def _lut4_row(m, entries, index, width, name):
    """``entries[index]`` for a 4-bit ``index``: one ECP5 ``LUT4`` per bit that is not the
    same in every entry, whose ``INIT`` bit ``{D, C, B, A}`` is that bit of the entry."""
    row = Signal(width, name=name)
    for bit in range(width):
        init = sum(((entry >> bit) & 1) << position for position, entry in enumerate(entries))
        if init in (0, 0xFFFF):
            m.d.comb += row[bit].eq(init & 1)
            continue
        m.submodules[f"{name}_bit{bit}"] = Instance(
            "LUT4", p_INIT=C(init, 16), i_A=index[0], i_B=index[1], i_C=index[2],
            i_D=index[3], o_Z=row[bit])
    return row


# The dot products.

def dot_latency(config):
    """Columns of :func:`dots_datapath`: the products and the sums."""
    specs = _specs(config.multiplications())
    group = [specs[f"normal_square_{axis}"] for axis in _AXES]
    for light in range(config.lanes):
        group += [specs[f"dot_{v}{light}{axis}"] for v in "lh" for axis in _AXES]
    return group_latency(group, config.pipeline, settle=True) + 4


def dots_datapath(m, pipe, config, inputs, vectors, *, behavioural_dsp=False, live=None):
    """``N.N`` and the exact dot products ``N.V`` of the vectors ``vectors`` (names such as
    ``"l0"``, ``"h0"``) of ``inputs`` (``{field: Value}``), on ``pipe``.

    Returns ``live`` with ``"x"`` (``N.N``, unsigned) and ``"dot_{vector}"`` (signed, codes of
    ``config.dot_format``) added, registers of the last column.
    """
    specs = _specs(config.multiplications())
    requests, signs = {}, {}
    normal = {axis: _magnitude(inputs[f"n{axis}"]) for axis in _AXES}
    for axis in _AXES:
        magnitude, _ = normal[axis]
        requests[f"sq_{axis}"] = (specs[f"normal_square_{axis}"], magnitude, magnitude)
    for vector in vectors:
        for axis in _AXES:
            magnitude, negative = _magnitude(inputs[f"{vector}{axis}"])
            key = f"p_{vector}{axis}"
            requests[key] = (specs[f"dot_{vector}{axis}"], normal[axis][0], magnitude)
            signs[f"s_{vector}{axis}"] = negative ^ normal[axis][1]
    live = products(m, pipe, {**(live or {}), **signs}, requests, config.pipeline,
                    behavioural_dsp=behavioural_dsp, name="dots", settle=True)
    # The signs applied as -p = ~p + 1 in two columns, the complement (LUTs) and then the
    # increment (a carry chain), so that no column holds a LUT after a carry chain; then the
    # three terms summed in two columns, one carry chain each.
    width = config.dot_format.word_bits
    x_width = config.x_format.word_bits
    complements = {}
    for vector in vectors:
        for axis in _AXES:
            product = live.pop(f"p_{vector}{axis}")
            negative = live[f"s_{vector}{axis}"]
            complements[f"c_{vector}{axis}"] = narrow(product, width) ^ negative.replicate(width)
    live = pipe.register({**live, **complements}, "dot_complement")
    terms = {}
    for vector in vectors:
        for axis in _AXES:
            complement = live.pop(f"c_{vector}{axis}")
            negative = live.pop(f"s_{vector}{axis}")
            terms[f"t_{vector}{axis}"] = (complement + negative)[:width].as_signed()
    live = pipe.register({**live, **terms}, "dot_signed")
    partial = {"x01": narrow(live.pop("sq_x") + live.pop("sq_y"), x_width)}
    for vector in vectors:
        partial[f"d01_{vector}"] = (live.pop(f"t_{vector}x") + live.pop(f"t_{vector}y"))[
            :width].as_signed()
    live = pipe.register({**live, **partial}, "dot_partial")
    sums = {"x": narrow(live.pop("x01") + live.pop("sq_z"), x_width)}
    for vector in vectors:
        sums[f"dot_{vector}"] = (live.pop(f"d01_{vector}") + live.pop(f"t_{vector}z"))[
            :width].as_signed()
    return pipe.register({**live, **sums}, "dot_sums")


# The colour combine.

def combine_latency(config):
    """Columns of :func:`combine_datapath`: two groups of fabric products, the sum and the
    division with the saturation."""
    specs = _specs(config.multiplications())
    first = [specs[f"ka{c}"] for c in CHANNELS] + \
        [specs[f"{k}{light}{c}"] for k in ("kd", "ks") for light in range(config.lanes)
         for c in CHANNELS]
    second = [specs[f"lc{light}{c}"] for light in range(config.lanes) for c in CHANNELS]
    # The sum: a tree over the lanes, ceil(log2(lanes + 1)) levels, or the accumulation of the
    # lights in turn, one column.
    sum_levels = 1 if config.clocks_per_fragment > 1 else config.lanes.bit_length()
    return (group_latency(first, config.pipeline) + 1 + group_latency(second, config.pipeline) +
            sum_levels + 2 + group_latency([specs["divide"]], config.pipeline))


def combine_datapath(m, pipe, config, colours, diffuse, specular, *, live=None):
    """The output codes ``{r, g, b}`` on ``pipe`` (:func:`fxshade.model.lighting.combine`).

    ``colours`` is ``{field: Value}`` of the colour fields (``ka* kd* ks* la* lc{i}*``);
    ``diffuse`` and ``specular`` the lists, one per lane, of the gated ``D`` and ``S``
    codes. Returns ``{"r", "g", "b"}``: registers of the last column, unsigned
    ``colour_bits`` wide. With lights multiplexed on one lane, the lights of a fragment
    arrive as ``lights`` consecutive valid samples, and only the last leaves the pipe valid
    (:func:`_accumulate_lights`).
    """
    specs = _specs(config.multiplications())
    pipeline = config.pipeline
    requests = {}
    for c in CHANNELS:
        requests[f"ka{c}"] = (specs[f"ka{c}"], colours[f"ka{c}"], colours[f"la{c}"])
        for light, (d, s) in enumerate(zip(diffuse, specular)):
            requests[f"kd{light}{c}"] = (specs[f"kd{light}{c}"], d, colours[f"kd{c}"])
            requests[f"ks{light}{c}"] = (specs[f"ks{light}{c}"], s, colours[f"ks{c}"])
    lanes = len(diffuse)
    light_colours = {f"lc{light}{c}": colours[f"lc{light}{c}"]
                     for light in range(lanes) for c in CHANNELS}
    live = products(m, pipe, {**(live or {}), **light_colours}, requests, pipeline,
                    name="combine_terms")
    f = config.combine_frac
    fd = f - config.cos_frac
    fs = f - config.specular_format.frac_bits
    terms = {}
    for c in CHANNELS:
        for light in range(lanes):
            terms[f"term{light}{c}"] = narrow((live.pop(f"kd{light}{c}") << fd) +
                                              (live.pop(f"ks{light}{c}") << fs),
                                              config.term_bits)
    live = pipe.register({**live, **terms}, "combine_term")
    requests = {f"lt{light}{c}": (specs[f"lc{light}{c}"], live.pop(f"term{light}{c}"),
                                  live.pop(f"lc{light}{c}"))
                for c in CHANNELS for light in range(lanes)}
    live = products(m, pipe, live, requests, pipeline, name="combine_light")
    # A = ka la 2**F + sum of the lights' terms: a binary tree, a register column a level.
    width = config.accumulator_bits
    if config.clocks_per_fragment > 1:
        live = _accumulate_lights(m, pipe, config, live)
        addends = {c: [live.pop(f"acc{c}")] for c in CHANNELS}
    else:
        addends = {c: [live.pop(f"ka{c}") << f] + [live.pop(f"lt{light}{c}")
                                                    for light in range(lanes)]
                   for c in CHANNELS}
    level = 0
    while any(len(values) > 1 for values in addends.values()):
        summed = {}
        for c, values in addends.items():
            for index in range(0, len(values), 2):
                pair = values[index:index + 2]
                summed[f"a{c}{index // 2}"] = narrow(sum(pair[1:], pair[0]), width)
        live = pipe.register({**live, **summed}, f"combine_sum{level}")
        addends = {c: [live.pop(f"a{c}{index}") for index in range((len(values) + 1) // 2)]
                   for c, values in addends.items()}
        level += 1
    c_max = config.colour_max
    # B = (A + C 2**(F - 1)) >> F: A / (C 2**F) rounded, before the division by C.
    rounded = {f"b{c}": _round_shift(m, addends[c][0] + ((c_max - 1) << (f - 1)), f,
                                     config.rounded_bits, f"combine_{c}") for c in CHANNELS}
    live = pipe.register({**live, **rounded}, "combine_round")
    magic, shift = config.divide_constants
    spec = specs["divide"]
    # Only B < C**2 leaves unsaturated, so only its low bits enter the division: a quotient
    # of the bits above is never used, and the carry chains are that much shorter. With split
    # adders the division's shifts and adds take a register column a level.
    kept = min(spec.a_width, (c_max * c_max - 1).bit_length())
    saturated, requests = {}, {}
    for c in CHANNELS:
        b = live.pop(f"b{c}")
        saturated[f"sat{c}"] = b >= c_max * c_max
        requests[f"p{c}"] = (spec, narrow(b[:kept], spec.a_width), None)
    live = products(m, pipe, {**live, **saturated}, requests, pipeline, name="divide")
    out = {}
    for c in CHANNELS:
        quotient = live.pop(f"p{c}")
        name_unused(m, quotient[:shift], f"divide_{c}")
        out[c] = Mux(live.pop(f"sat{c}"), c_max, narrow(quotient[shift:], config.colour_bits))
    registered = pipe.register({**live, **out}, "out")
    return {c: registered.pop(c) for c in CHANNELS}, registered


def _accumulate_lights(m, pipe, config, live):
    """One column that sums the terms of the lights of a fragment, which arrive in turn:
    ``A = ka la 2**F + sum_i lt_i``, from the ``ka{c}`` and ``lt0{c}`` of ``live``.

    The issuer sends the ``lights`` samples of a fragment on consecutive enabled clocks, so
    the samples that reach this column are whole groups in order: a counter of the valid
    samples tells the first of a group (which starts the sum) from the others (which add to
    the column's own register), and the column's valid bit is that of the last sample alone.
    """
    count = config.lights
    index = Signal(range(count), name="combine_light_index")
    with m.If(pipe.enable & pipe.valid):
        m.d.sync += index.eq(Mux(index == count - 1, 0, index + 1))
    width = config.accumulator_bits
    f = config.combine_frac
    held = {c: Signal(width, name=f"combine_acc_held_{c}") for c in CHANNELS}
    sums = {f"acc{c}": narrow(Mux(index == 0, live.pop(f"ka{c}") << f, held[c]) +
                              live.pop(f"lt0{c}"), width) for c in CHANNELS}
    live = pipe.register({**live, **sums, "acc_last": index == count - 1}, "combine_acc")
    m.d.comb += [held[c].eq(live[f"acc{c}"]) for c in CHANNELS]
    pipe.valid = pipe.valid & live.pop("acc_last")
    return live


# The lighting unit.

def lighting_latency(config):
    """Clock edges from the acceptance of a fragment to its colour, without stalls. With the
    lights multiplexed, the issuer's register and the ``lights - 1`` clocks before the last
    light enters come first; a free-running pipeline adds its output FIFO's
    :data:`~fxshade.hdl.stall.CREDIT_LATENCY`."""
    specs = _specs(config.multiplications())
    scale = group_latency([specs["scale_l0"], specs["scale_h0"]], config.pipeline,
                          settle=True)
    issue = config.clocks_per_fragment if config.clocks_per_fragment > 1 else 0
    # The gates' flags; the magnitudes' complement, rounding and choice by e.
    return (issue + dot_latency(config) + 1 + rsqrt_latency(config.rsqrt, config.pipeline) + 3 +
            scale + 1 + lobe_columns(config.lobe) + combine_latency(config) +
            stall_latency(config.pipeline))


def _stream_signature(formats):
    return stream.Signature(data.StructLayout({name: shape_of(fmt)
                                               for name, fmt in formats.items()}))


class _StageComponent(wiring.Component):
    """A stage as a stream component: ``input`` and ``output`` streams of struct payloads
    (one field per port field, in order; one plain output when there is one field)."""

    def __init__(self, input_formats, output_formats, *, pipeline):
        self._pipeline = pipeline
        if len(output_formats) == 1:
            output = stream.Signature(shape_of(next(iter(output_formats.values()))))
        else:
            output = _stream_signature(output_formats)
        super().__init__({"input": In(_stream_signature(input_formats)), "output": Out(output)})

    def _build(self, datapath):
        m = Module()
        pipe = build_stream(m, lambda pipe: datapath(m, pipe),
                            registered_stall=self._pipeline.registered_stall,
                            free_running=self._pipeline.free_running,
                            memory_attrs=memory_attributes(self._pipeline.multiplier, "ram"),
                            delay_attrs=memory_attributes(self._pipeline.multiplier, "delay"),
                            in_valid=self.input.valid, in_ready=self.input.ready,
                            out_valid=self.output.valid, out_ready=self.output.ready,
                            out_payload=self.output.payload)
        columns = stage_latency(pipe.columns, self._pipeline)
        assert columns == self.latency, (type(self).__name__, columns, self.latency)
        return m


def stage_latency(columns, pipeline):
    """The latency of a stage of ``columns`` register columns built alone on ``pipeline``:
    with ``free_running``, its output FIFO's
    :data:`~fxshade.hdl.stall.CREDIT_LATENCY` clocks more."""
    return columns + stall_latency(pipeline)


class LightingUnit(_StageComponent):
    """The fragment-lighting unit (:mod:`fxshade.model.lighting`) as a stream pipeline.

    Columns: the dot products ``N.N``, ``N.L_i``, ``N.H_i`` (sign and magnitude products) and
    their sums; the rsqrt of ``N.N`` (range reduction, seed ROM, Newton-Raphson), the dots
    riding along; the magnitudes ``|d|' = round(|d| 2**-e)`` and the gates ``N.L_i > 0``; the
    scalings ``|d|' y``; the lobes, one lane per light, the diffuse terms and the material
    riding along; the colour combine. One fragment per clock; the pipeline stalls as a whole
    (the stall a register with ``pipeline.registered_stall``).

    Parameters
    ----------
    config : LightingConfig, optional
    behavioural_dsp : bool
        Build the DSP multipliers of the ``ecp5`` mapping from Amaranth arithmetic.

    Members
    -------
    input : ``In(stream.Signature(StructLayout(...)))``
        One field per input of :func:`fxshade.model.lighting.lighting_fields`.
    output : ``Out(stream.Signature(StructLayout({"r", "g", "b"})))``
        The colour codes, equal to :func:`fxshade.model.lighting.lighting_evaluate`.
    """

    def __init__(self, config=None, *, behavioural_dsp=False):
        config = LightingConfig() if config is None else config
        if not isinstance(config, LightingConfig):
            raise TypeError(f"config must be a LightingConfig, not {type(config).__name__}")
        self._config = config
        self._behavioural_dsp = bool(behavioural_dsp)
        inputs, outputs = lighting_fields(config)
        super().__init__(inputs, outputs, pipeline=config.pipeline)

    @property
    def latency(self):
        return lighting_latency(self._config)

    def elaborate(self, platform):
        inputs, _ = lighting_fields(self._config)
        if self._config.clocks_per_fragment == 1:
            payload = self.input.payload
            return self._build(lambda m, pipe: self._datapath(
                m, pipe, {name: getattr(payload, name) for name in inputs}))
        return self._build_multiplexed(inputs)

    def _build_multiplexed(self, inputs):
        """The lights in turn on one lane: an issuer register takes a fragment, and sends
        light ``k``'s vectors and colour as light 0 of a one-lane pipeline on ``lights``
        consecutive enabled clocks; the next fragment is taken on the clock of the last."""
        m = Module()
        count = self._config.lights
        hold = Signal(self.input.payload.shape(), name="issue_hold", reset_less=True)
        busy = Signal(name="issue_busy")
        index = Signal(range(count), name="issue_index")
        last = index == count - 1
        # The pipeline's clock enable, and whether it may take a sample: the same signal, but
        # for a free-running pipeline, whose enable is 1 and whose credits gate the input.
        pipe_ready = Signal(name="issue_pipe_ready")
        issue_enable = Signal(name="issue_enable")
        m.d.comb += self.input.ready.eq(pipe_ready & (~busy | last))
        accepted = self.input.valid & self.input.ready
        with m.If(issue_enable):
            with m.If(busy):
                m.d.sync += index.eq(Mux(last, 0, index + 1))
                with m.If(last):
                    m.d.sync += busy.eq(0)
            with m.If(accepted):
                m.d.sync += [hold.eq(self.input.payload), busy.eq(1), index.eq(0)]
        values = {}
        for name in inputs:
            if name.startswith(("l0", "h0", "lc0")):
                prefix = name[:2] if name.startswith("lc") else name[:1]
                axis = name[len(prefix) + 1:]
                values[name] = select([getattr(hold, f"{prefix}{light}{axis}")
                                       for light in range(count)], index)
            elif not name.startswith(("l", "h")) or name.startswith("la"):
                values[name] = getattr(hold, name)
        pipeline = self._config.pipeline
        pipe = build_stream(m, lambda pipe: self._datapath(m, pipe, values),
                            registered_stall=pipeline.registered_stall,
                            free_running=pipeline.free_running,
                            accepted=accepted if pipeline.free_running else None,
                            memory_attrs=memory_attributes(pipeline.multiplier, "ram"),
                            delay_attrs=memory_attributes(pipeline.multiplier, "delay"),
                            in_valid=busy, in_ready=pipe_ready, out_valid=self.output.valid,
                            out_ready=self.output.ready, out_payload=self.output.payload)
        m.d.comb += issue_enable.eq(pipe.enable)
        columns = stage_latency(pipe.columns + count, pipeline)
        assert columns == self.latency, (pipe.columns, count, self.latency)
        return m

    def _datapath(self, m, pipe, values):
        config = self._config
        behavioural = self._behavioural_dsp
        vectors = [f"{v}{light}" for light in range(config.lanes) for v in "lh"]
        colours = {name: value for name, value in values.items()
                   if name.startswith(("ka", "kd", "ks", "la", "lc"))}
        pipe.carry_in({**colours, "n": values["n"]})
        live = dots_datapath(m, pipe, config, values, vectors, behavioural_dsp=behavioural)
        # The gates N.L > 0: whether d is not zero, by ORs of four bits in one column and of
        # those in the next (with the sign), instead of a tree three LUTs deep.
        diffuse_vectors = [vector for vector in vectors if vector.startswith("l")]
        flags = {}
        for vector in diffuse_vectors:
            dot = live[f"dot_{vector}"]
            flags[f"nonzero_{vector}"] = Cat(*(dot[i:i + 4].any()
                                               for i in range(0, len(dot), 4)))
        live = pipe.register({**live, **flags}, "dot_flags")
        for vector in diffuse_vectors:
            live[f"gate_{vector}"] = ~live[f"dot_{vector}"][-1] & \
                live.pop(f"nonzero_{vector}").any()
        y, e, live = rsqrt_datapath(m, pipe, config.rsqrt, live.pop("x"), config.pipeline,
                                    behavioural_dsp=behavioural, live=live)
        # |d|' = round(|d| 2**-e) at dot_frac bits, |d| = (d ^ s) + s for the sign s: the
        # complement in one column, the increment and the rounding by each candidate shift,
        # one carry chain each, in the next, and e's choice in the one after.
        magnitude_fmt = config.dot_magnitude_format
        rsqrt = config.rsqrt
        columns = {"y": y, "e": e}
        for vector in vectors:
            dot = live.pop(f"dot_{vector}")
            negative = dot[-1]
            columns[f"complement_{vector}"] = dot.as_unsigned() ^ negative.replicate(len(dot))
            columns[f"neg_{vector}"] = negative
            if vector in diffuse_vectors:
                columns[f"gate_{vector}"] = live.pop(f"gate_{vector}")
        live = pipe.register(columns, "dot_abs")
        for vector in vectors:
            complement = live.pop(f"complement_{vector}")
            negative = live[f"neg_{vector}"] if vector.startswith("h") else \
                live.pop(f"neg_{vector}")
            for shift in rsqrt.shifts:
                live[f"round_{vector}_{shift}"] = _round_shift(
                    m, complement, config.dot_exact_frac - magnitude_fmt.frac_bits + shift,
                    magnitude_fmt.word_bits, f"dot_{vector}_{shift}", carry=negative)
        live = pipe.register(live, "dot_rounded")
        e = live.pop("e")
        for vector in vectors:
            shifted = None
            for shift in rsqrt.shifts:
                candidate = live.pop(f"round_{vector}_{shift}")
                shifted = candidate if shifted is None else Mux(e == shift, candidate, shifted)
            # A refused term (N.L <= 0, or N.H < 0, which the lobe's clamp makes 0) is a zero
            # magnitude, so that its scaled value rounds to 0 with no choice after the rounding.
            kept = live[f"gate_{vector}"] if vector in diffuse_vectors else \
                ~live.pop(f"neg_{vector}")
            live[f"mag_{vector}"] = Mux(kept, shifted, 0)
        live = pipe.register(live, "dot_magnitudes")
        specs = _specs(config.multiplications())
        requests = {f"scaled_{vector}": (specs[f"scale_{vector}"], live.pop(f"mag_{vector}"),
                                         live["y"]) for vector in vectors}
        live.pop("y")
        live = products(m, pipe, live, requests, config.pipeline, behavioural_dsp=behavioural,
                        name="scale", settle=True)
        shift = magnitude_fmt.frac_bits + rsqrt.y_format.frac_bits - config.cos_frac
        cos_fmt = config.cos_format
        rounded = {}
        for light in range(config.lanes):
            for v in "lh":
                vector = f"{v}{light}"
                value = _round_shift(m, live.pop(f"scaled_{vector}"), shift,
                                     cos_fmt.word_bits - 1, f"scale_{vector}")
                if v == "h":
                    rounded[f"cos{light}"] = narrow(value, cos_fmt.word_bits)
                else:
                    rounded[f"gate{light}"] = live.pop(f"gate_{vector}")
                    rounded[f"diffuse{light}"] = narrow(value, config.diffuse_format.word_bits)
        live = pipe.register({**live, **rounded}, "scale_round")
        lanes = [{"cos": live.pop(f"cos{light}").as_signed(), "gate": live.pop(f"gate{light}"),
                  "diffuse": live.pop(f"diffuse{light}")} for light in range(config.lanes)]
        assert not live, sorted(live)
        # The lobes: lane 0 on the main pipe with the material and every lane's diffuse term
        # and gate carried; the other lanes on forks of it, in the same columns.
        n = pipe.carry_out("n")["n"]
        for light, lane in enumerate(lanes):
            pipe.carry_in({f"diffuse{light}": lane["diffuse"], f"gate{light}": lane["gate"]})
        forks = [pipe] + [pipe.fork() for _ in lanes[1:]]
        specular = []
        for light, (lane, lane_pipe) in enumerate(zip(lanes, forks)):
            specular.append(lobe_datapath(m, lane_pipe, config.lobe, cos=lane["cos"], n=n,
                                          behavioural_dsp=behavioural, prefix=f"lobe{light}_"))
        pipe.join(forks[1:])
        carried = pipe.carry_out()
        diffuse = [carried.pop(f"diffuse{light}") for light in range(config.lanes)]
        gated = [Mux(carried.pop(f"gate{light}"), s, 0) for light, s in enumerate(specular)]
        out, rest = combine_datapath(m, pipe, config, carried, diffuse, gated)
        assert not rest, sorted(rest)
        return _cat_fields(out)


def _cat_fields(out):
    return Cat(*(out[c] for c in CHANNELS))


class RsqrtUnit(_StageComponent):
    """The rsqrt stage alone: ``x`` in, ``y`` and ``e`` out (:class:`RsqrtConfig`)."""

    def __init__(self, config=None, pipeline=None, *, behavioural_dsp=False):
        from fxshade.model.config import Pipeline
        self._config = RsqrtConfig() if config is None else config
        self._pipeline = Pipeline() if pipeline is None else pipeline
        self._behavioural_dsp = bool(behavioural_dsp)
        super().__init__({"x": self._config.x},
                         {"y": self._config.y_format, "e": self._config.shift_format},
                         pipeline=self._pipeline)

    @property
    def latency(self):
        return stage_latency(rsqrt_latency(self._config, self._pipeline), self._pipeline)

    def elaborate(self, platform):
        def datapath(m, pipe):
            y, e, _ = rsqrt_datapath(m, pipe, self._config, self.input.payload.x,
                                     self._pipeline, behavioural_dsp=self._behavioural_dsp)
            return Cat(y, e)
        return self._build(datapath)


class DotUnit(_StageComponent):
    """The dot-product stage alone: ``N`` and one vector ``V`` in, ``N.N`` and ``N.V`` out,
    exact, at the formats of a :class:`LightingConfig` (``V`` as its ``L``)."""

    def __init__(self, config=None, *, behavioural_dsp=False):
        self._config = (LightingConfig() if config is None else config).replace(lights=1)
        self._behavioural_dsp = bool(behavioural_dsp)
        inputs = {f"n{axis}": self._config.normal_format for axis in _AXES}
        inputs.update({f"v{axis}": self._config.direction_format for axis in _AXES})
        super().__init__(inputs, {"nn": self._config.x_format, "nv": self._config.dot_format},
                         pipeline=self._config.pipeline)

    @property
    def latency(self):
        return stage_latency(dot_latency(self._config), self._config.pipeline)

    def elaborate(self, platform):
        def datapath(m, pipe):
            payload = self.input.payload
            values = {f"n{axis}": getattr(payload, f"n{axis}") for axis in _AXES}
            values.update({f"l0{axis}": getattr(payload, f"v{axis}") for axis in _AXES})
            # The stage's h0 products are not built: only one vector.
            live = dots_datapath(m, pipe, self._config, values, ["l0"],
                                 behavioural_dsp=self._behavioural_dsp)
            return Cat(live["x"], live["dot_l0"])
        return self._build(datapath)


class CombineUnit(_StageComponent):
    """The colour-combine stage alone: the gated ``D_i`` and ``S_i`` codes and the colours
    in, ``{r, g, b}`` out, at the formats of a :class:`LightingConfig`."""

    def __init__(self, config=None):
        # The stage alone takes every light's terms at once: the parallel form.
        self._config = (LightingConfig() if config is None else config).replace(
            light_mode="parallel")
        super().__init__(combine_fields(self._config), lighting_fields(self._config)[1],
                         pipeline=self._config.pipeline)

    @property
    def latency(self):
        return stage_latency(combine_latency(self._config), self._config.pipeline)

    def elaborate(self, platform):
        config = self._config

        def datapath(m, pipe):
            payload = self.input.payload
            values = {name: getattr(payload, name) for name in combine_fields(config)}
            diffuse = [values.pop(f"d{light}") for light in range(config.lights)]
            specular = [values.pop(f"s{light}") for light in range(config.lights)]
            out, _ = combine_datapath(m, pipe, config, values, diffuse, specular)
            return _cat_fields(out)
        return self._build(datapath)


def combine_fields(config):
    """The input fields of the combine stage: ``d{i}`` and ``s{i}`` per light (gated), then
    the colour fields of the lighting unit, in its order."""
    inputs, _ = lighting_fields(config)
    fields = {}
    for light in range(config.lights):
        fields[f"d{light}"] = config.diffuse_format
        fields[f"s{light}"] = config.specular_format
    fields.update({name: fmt for name, fmt in inputs.items()
                   if name.startswith(("ka", "kd", "ks", "la", "lc"))})
    return fields
