"""Multiplication by a constant with shifts and adds, in canonical signed-digit form."""

from amaranth.hdl import C, Cat, Signal, signed

from .fixed import narrow

__all__ = ["csd_digits", "constant_multiply", "pipelined_constant_multiply",
           "constant_multiply_latency"]


def csd_digits(constant):
    """The canonical signed-digit form of a non-negative integer.

    Returns
    -------
    list of (int, int)
        ``(shift, sign)`` pairs with ``sign`` in {-1, +1} and no two adjacent shifts, such that
        ``constant == sum(sign << shift)``; the fewest non-zero digits of any signed-digit form.
    """
    if isinstance(constant, bool) or not isinstance(constant, int) or constant < 0:
        raise ValueError(f"constant must be a non-negative int, not {constant!r}")
    digits = []
    shift = 0
    while constant:
        if constant & 1:
            sign = 1 if constant & 3 == 1 else -1
            digits.append((shift, sign))
            constant -= sign
        constant >>= 1
        shift += 1
    return digits


def _balanced_sum(terms):
    # A tree, not a chain: the adder depth is log2 of the number of terms.
    while len(terms) > 1:
        terms = [terms[i] + terms[i + 1] if i + 1 < len(terms) else terms[i]
                 for i in range(0, len(terms), 2)]
    return terms[0]


def constant_multiply(value, constant):
    """``value * constant`` for an unsigned ``value`` and a non-negative int ``constant``.

    Built from shifted copies of ``value`` added and subtracted by the canonical signed digits
    of ``constant``, as balanced adder trees; there is no multiplier.

    Parameters
    ----------
    value : Value
    constant : int

    Returns
    -------
    Value
        Unsigned, ``len(value) + constant.bit_length()`` bits wide: the width of the exact
        product, as of Amaranth's ``*``.
    """
    width = len(value) + constant.bit_length()
    digits = csd_digits(constant)
    if not digits:
        return C(0, max(width, 1))
    positive = [value << shift for shift, sign in digits if sign > 0]
    negative = [value << shift for shift, sign in digits if sign < 0]
    product = _balanced_sum(positive)
    if negative:
        # The positive digits always outweigh the negative ones: the difference is the exact,
        # non-negative product, so narrowing it to the product width is exact.
        product = product - _balanced_sum(negative)
    return narrow(product, width)


def constant_multiply_latency(constant):
    """Enabled clock edges of :func:`pipelined_constant_multiply` by ``constant``: one per
    level of the tree of its signed digits (0 for a constant of one digit or none)."""
    return (len(csd_digits(constant)) - 1).bit_length()


def _low_bits(value, count):
    """The low ``count`` bits of the signed ``value``, sign-extended where it is narrower."""
    if len(value) < count:
        value = Cat(value, value[-1].replicate(count - len(value)))
    return value[:count]


def pipelined_constant_multiply(m, value, constant, *, enable, name):
    """:func:`constant_multiply` with a register column after each level of the adder tree,
    under the clock enable ``enable``: one carry chain a column. The signed digits are summed
    as signed terms (the total is the exact, non-negative product), ``constant_multiply_latency``
    edges after ``value``.

    Each partial sum is as wide as the bound of its digits needs, and its low bits below the
    other term's lowest digit pass by the adder, so that a carry chain covers only the bits
    where both terms can be non-zero."""
    width = len(value) + constant.bit_length()
    digits = csd_digits(constant)
    if not digits:
        return C(0, max(width, 1))
    largest = (1 << len(value)) - 1
    # Terms: (value, sign, low, bound): a signed value whose bits below `low` are zero and
    # whose magnitude is at most `bound`. A negative digit is subtracted where it meets another
    # term (no negation, whose operand the export cannot widen).
    unsigned_value = Cat(value, C(0, 1)).as_signed()
    terms = [(unsigned_value << shift, sign, shift, largest << shift) for shift, sign in digits]
    level = 0
    while len(terms) > 1:
        terms.sort(key=lambda term: -term[1])    # positive terms first, stable
        pairs = [terms[i:i + 2] for i in range(0, len(terms), 2)]
        terms = []
        for index, pair in enumerate(pairs):
            if len(pair) == 1:
                total, sign, low, bound = pair[0]
            else:
                (a, sa, la, ba), (b, sb, lb, bb) = pair
                # Below `split` b is zero (and so is a below its own low bit, in a sum): there
                # a's or b's bits pass by the adder, with no carry or borrow out of them.
                if sa == sb:
                    split = max(la, lb)
                    below = _low_bits(a if la < lb else b, split)
                    high = (a >> split) + (b >> split)
                else:
                    split = lb
                    below = _low_bits(a, split)
                    high = (a >> split) - (b >> split)
                total = Cat(below, high).as_signed() if split else high
                low, sign, bound = min(la, lb), sa, ba + bb
            reg = Signal(signed(bound.bit_length() + 1), name=f"{name}_l{level}_{index}",
                         reset_less=True)
            with m.If(enable):
                m.d.sync += reg.eq(total)
            terms.append((reg, sign, low, bound))
        level += 1
    total, sign, _, _ = terms[0]
    assert sign > 0, "a non-negative constant's digits sum to a positive term"
    assert level == constant_multiply_latency(constant)
    return narrow(total.as_unsigned(), width)
