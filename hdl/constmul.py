"""Multiplication by a constant with shifts and adds, in canonical signed-digit form."""

from amaranth.hdl import C

from .fixed import narrow

__all__ = ["csd_digits", "constant_multiply"]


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
