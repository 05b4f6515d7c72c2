"""Multiplication by a constant with shifts and adds, in canonical signed-digit form."""

from amaranth.hdl import C, Signal, signed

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


def pipelined_constant_multiply(m, value, constant, *, enable, name):
    """:func:`constant_multiply` with a register column after each level of the adder tree,
    under the clock enable ``enable``: one carry chain a column. The signed digits are summed
    as signed terms (the total is the exact, non-negative product), ``constant_multiply_latency``
    edges after ``value``."""
    width = len(value) + constant.bit_length()
    digits = csd_digits(constant)
    if not digits:
        return C(0, max(width, 1))
    # Terms with their sign: a negative digit is subtracted where it meets another term (no
    # negation, whose operand the export cannot widen).
    terms = [((value << shift).as_signed(), sign) for shift, sign in digits]
    level = 0
    while len(terms) > 1:
        terms.sort(key=lambda term: -term[1])    # positive terms first, stable
        pairs = [terms[i:i + 2] for i in range(0, len(terms), 2)]
        terms = []
        for index, pair in enumerate(pairs):
            if len(pair) == 1:
                value_, sign = pair[0]
            else:
                (a, sa), (b, sb) = pair
                value_, sign = (a + b, sa) if sa == sb else (a - b, sa)
            # A partial sum of the digits lies within +-2**width: width + 1 signed bits.
            reg = Signal(signed(width + 1), name=f"{name}_l{level}_{index}", reset_less=True)
            with m.If(enable):
                m.d.sync += reg.eq(value_)
            terms.append((reg, sign))
        level += 1
    total, sign = terms[0]
    assert sign > 0, "a non-negative constant's digits sum to a positive term"
    terms = [total]
    assert level == constant_multiply_latency(constant)
    return narrow(terms[0].as_unsigned(), width)

