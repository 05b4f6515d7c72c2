"""Fixed-point helpers for the RTL: shapes of formats, exact narrowing and re-quantization.

Every helper here takes its widths from :class:`~fxshade.model.fixed.FixedFormat` objects of
the configuration; none computes a width of its own beyond Amaranth's exact arithmetic.
"""

from amaranth.hdl import C, Cat, Mux, Signal, signed, unsigned

from fxshade.model.fixed import Rounding

__all__ = ["shape_of", "narrow", "clamp_unit", "requantize", "requantize_difference", "name_unused",
           "select", "register", "carry_add"]


def shape_of(fmt):
    """The Amaranth shape of the codes of ``fmt``."""
    return signed(fmt.word_bits) if fmt.signed else unsigned(fmt.word_bits)


def name_unused(m, bits, name):
    # Bits dropped on purpose by a rounding. They are read by an OR whose one-bit result goes
    # nowhere but to a signal named "..._unused", which Verilator's lint takes as intentionally
    # unused and "keep" saves from Yosys's clean-up; synthesis removes the OR. So no wire of the
    # exported Verilog has bits that nothing reads.
    unused = Signal(name=f"{name}_unused", attrs={"keep": 1})
    m.d.comb += unused.eq(bits.any())


def register(m, value, enable, name):
    """A register named ``name``, of ``value``'s shape and without reset, that loads ``value``
    on each clock edge where ``enable`` is high; returned to read."""
    reg = Signal(value.shape(), name=name, reset_less=True)
    with m.If(enable):
        m.d.sync += reg.eq(value)
    return reg


def carry_add(m, x, y, carry, name):
    """``x + y + carry`` of unsigned values and a one-bit ``carry``, by one carry chain, as
    ``max(len(x), len(y)) + 1`` bits: the carry rides as the bit below ``y``, paired with a 1
    below ``x``, so that no second adder takes it. The sum is a signal named ``name``."""
    total = Signal(max(len(x), len(y)) + 2, name=name)
    m.d.comb += total.eq(Cat(C(1, 1), x) + Cat(carry, y))
    name_unused(m, total[0], f"{name}_carry_in")
    return total[1:]


def select(values, index):
    """``values[index]`` as a balanced tree of two-way multiplexers on the bits of ``index``
    (unsigned; an index past the end gives the last value). Unlike an ``Array``, it makes no
    parallel-case multiplexer, which Yosys writes as a Verilog function that Icarus rejects."""
    values = list(values)
    bit = 0
    while len(values) > 1:
        pairs = [values[i:i + 2] for i in range(0, len(values), 2)]
        values = [Mux(index[bit], pair[-1], pair[0]) for pair in pairs]
        bit += 1
    return values[0]


def narrow(value, width):
    """``value`` as an unsigned value of exactly ``width`` bits.

    The caller guarantees that the value is non-negative and below ``2**width`` (the
    configuration sizes every format to hold every value), so dropping the upper bits, which
    are provably zero, is exact; a narrower value is zero-extended. (Yosys's ``wreduce`` then
    removes the dropped bits from the logic.)
    """
    if len(value) >= width:
        return value[:width]
    return Cat(value, C(0, width - len(value)))


def clamp_unit(value, fmt):
    """``clamp(value, 0, 1)`` of codes of ``fmt``, as an unsigned code of
    ``fmt.frac_bits + 1`` bits (the datapath's first step)."""
    one = fmt.one
    clamped = Mux(value > one, one, value)
    if fmt.signed:
        clamped = Mux(value[-1], 0, clamped)
    return narrow(clamped.as_unsigned(), fmt.frac_bits + 1)


def requantize(m, value, from_frac, fmt, rounding, *, name):
    """Bring unsigned codes ``value`` with ``from_frac`` fraction bits to the format ``fmt``.

    ``NEAREST`` adds half an LSB of ``fmt`` and truncates; ``TRUNCATE`` drops the low bits;
    a format with more fraction bits is reached by an exact left shift. This is the hardware
    of :func:`fxshade.model.fixed.requantize`.

    Parameters
    ----------
    m : Module
        Where the combinational logic goes.
    value : Value
        Unsigned codes whose re-quantized value fits ``fmt`` (guaranteed by the configuration).
    from_frac : int
    fmt : FixedFormat
    rounding : Rounding
    name : str
        Prefix of the signals created.

    Returns
    -------
    Signal
        ``fmt.word_bits`` wide.
    """
    result = Signal(unsigned(fmt.word_bits), name=name)
    shift = from_frac - fmt.frac_bits
    if shift <= 0:
        m.d.comb += result.eq(narrow(value << -shift, fmt.word_bits))
        return result
    # A signal, so that the value is computed once for both of its parts.
    full = Signal(len(value), name=f"{name}_full")
    m.d.comb += full.eq(value)
    value = full
    if Rounding.parse(rounding) is Rounding.NEAREST:
        sum_ = value + (1 << (shift - 1))
        rounded = Signal(sum_.shape(), name=f"{name}_rounded")
        m.d.comb += rounded.eq(sum_)
        value = rounded
    name_unused(m, value[:shift], f"{name}_low")
    m.d.comb += result.eq(narrow(value[shift:], fmt.word_bits))
    return result


def requantize_difference(m, minuend, value, from_frac, fmt, rounding, *, name, stage=None):
    """``requantize(max(0, minuend - value), ...)`` as one subtraction and a clamp of its sign.

    With ``NEAREST``, half an LSB of ``fmt`` is folded into the constant: ``floor((max(0, K - v)
    + h) / 2**s)`` equals ``max(0, floor((K + h - v) / 2**s))`` for ``h < 2**s``, since for
    ``v > K`` both sides are 0. So the result takes one carry chain instead of a compare, a
    subtraction and a rounding add; it equals :func:`requantize` of the clamped difference, bit
    for bit.

    Parameters
    ----------
    m : Module
        Where the combinational logic goes.
    minuend : int
        The constant ``K``, a non-negative code with ``from_frac`` fraction bits.
    value : Value
        Unsigned codes ``v`` with ``from_frac`` fraction bits.
    from_frac : int
    fmt : FixedFormat
        Holds the re-quantized ``max(0, K - v)`` (guaranteed by the configuration).
    rounding : Rounding
    name : str
        Prefix of the signals created.
    stage : callable, optional
        Takes a value and returns it one register column later; the subtraction's carry chain
        is then cut in two halves before that column, the high one computed for both values of
        the low one's carry, and the choice by that carry and the clamp come after it. The
        result is that much later.

    Returns
    -------
    Signal
        ``fmt.word_bits`` wide.
    """
    result = Signal(unsigned(fmt.word_bits), name=name)
    shift = from_frac - fmt.frac_bits
    increment = (1 << (shift - 1)) if shift > 0 and Rounding.parse(rounding) is Rounding.NEAREST \
        else 0
    # Signed, of Amaranth's exact width: the top bit is the sign of K + h - v.
    constant = minuend + increment
    difference_ = C(constant) - value
    difference = Signal(difference_.shape(), name=f"{name}_difference")
    if stage is None:
        m.d.comb += difference.eq(difference_)
    else:
        # The carry chain is cut in two, with a carry select: the low half's difference and its
        # carry-out (no borrow) are staged with both candidates of the high half, K_high -
        # v_high - 1 and K_high - v_high, and the next column picks one by that carry.
        width = len(difference)
        half = (width + 1) // 2
        v = Cat(value, C(0, width - len(value)))[:width]
        low = (C(constant % (1 << half) + (1 << half), half + 1) - v[:half])[:half + 1]
        k_high = constant >> half
        wrap = 1 << (width - half)
        borrow = (C(k_high + wrap - 1, width - half + 1) - v[half:])[:width - half]
        exact = (C(k_high + wrap, width - half + 1) - v[half:])[:width - half]
        staged = stage(Cat(low, borrow, exact))
        carry = staged[half]
        borrow = staged[half + 1:width + 1]
        exact = staged[width + 1:]
        m.d.comb += difference.eq(Cat(staged[:half], Mux(carry, exact, borrow)))
    # The bits that reach the result; those above them up to the sign are zero whenever the
    # sign is clear, and the low ones are dropped by the rounding.
    start = max(shift, 0)
    stop = min(start + fmt.word_bits - max(-shift, 0), len(difference) - 1)
    if start:
        name_unused(m, difference[:start], f"{name}_low")
    if stop < len(difference) - 1:
        name_unused(m, difference[stop:-1], f"{name}_high")
    magnitude = narrow(difference[start:stop].as_unsigned() << max(-shift, 0), fmt.word_bits)
    # An AND with the inverted sign rather than a multiplexer to 0: Yosys would map the latter
    # onto the register's synchronous reset, which on ECP5 shares its LUT with the clock enable
    # and so puts the pipeline's stall on the path.
    m.d.comb += result.eq(magnitude & ~difference[-1].replicate(fmt.word_bits))
    return result
