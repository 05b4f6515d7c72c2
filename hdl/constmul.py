"""Multiplication by a constant with shifts and adds: by its canonical signed digits in one
column, or by its set bits in a pipelined adder tree."""

from amaranth.hdl import C, Cat

from .fixed import carry_add, narrow, register

__all__ = ["csd_digits", "constant_multiply", "pipelined_constant_multiply",
           "constant_multiply_latency", "CHAIN_BITS"]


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


#: Bits above which a carry chain of :func:`pipelined_constant_multiply` is cut in two
#: registered halves. On an ECP5-6 (nextpnr) a carry cell adds 0.07 ns a bit pair, so that a
#: 40-bit chain with its register and a 1.5 ns route fits 4.3 ns; a 60-bit chain (a 32-bit value
#: times a 28-bit constant) was the lighting unit's critical path (4.9 ns).
CHAIN_BITS = 40


def _set_bits(constant):
    return [shift for shift in range(constant.bit_length()) if constant >> shift & 1]


def _plan(constant, width):
    """The adder tree of :func:`pipelined_constant_multiply` for a ``width``-bit value: a list
    of levels, each ``(ops, split)``. ``split`` says that the level's chains are cut in two
    halves; ``ops`` are, over the previous level's terms (the first level's are the constant's
    set bits, by increasing shift), ``("pass", i, low, bound)`` or ``("add", i, j, low, bound,
    at)``: the new term's bits below ``low`` are zero and its value is at most ``bound``; a
    sum's carry chain starts at bit ``at``, below which only one term has bits.

    Neighbours by shift are summed, so that a sum's chain covers only the bits where both can
    be non-zero.
    """
    largest = (1 << width) - 1
    terms = [(shift, largest << shift) for shift in _set_bits(constant)]
    levels = []
    while len(terms) > 1:
        ops, chains, merged = [], [], []
        for k in range(0, len(terms), 2):
            if k + 1 == len(terms):
                ops.append(("pass", k, *terms[k]))
                merged.append(terms[k])
                continue
            (la, ba), (lb, bb) = terms[k], terms[k + 1]
            low, bound, at = min(la, lb), ba + bb, max(la, lb)
            ops.append(("add", k, k + 1, low, bound, at))
            chains.append(bound.bit_length() - at)
            merged.append((low, bound))
        levels.append((ops, max(chains, default=0) > CHAIN_BITS))
        terms = merged
    return levels


def constant_multiply_latency(constant, width):
    """Enabled clock edges of :func:`pipelined_constant_multiply` by ``constant`` of a
    ``width``-bit value: one per level of its adder tree, two for a level whose chains are cut
    in halves (0 for a constant of one set bit or none)."""
    return sum(1 + split for _, split in _plan(constant, width))


def pipelined_constant_multiply(m, value, constant, *, enable, name):
    """``value * constant`` with a register column after each level of an adder tree of the
    constant's set bits (:func:`_plan`), under the clock enable ``enable``,
    ``constant_multiply_latency(constant, len(value))`` edges after ``value``. Exact.

    Unlike :func:`constant_multiply`, every term is added: the subtraction of canonical
    signed digits would put an inverting LUT before a carry chain. Each sum is as wide as its
    terms' bound, its low bits below the other term's lowest bit passing by the adder; a level
    with a chain longer than :data:`CHAIN_BITS` takes two columns: the low half of each chain
    and its carry-out, then the high half with that carry in."""
    width = len(value) + constant.bit_length()
    if not constant:
        return C(0, max(width, 1))
    terms = [value << shift for shift in _set_bits(constant)]
    for level, (ops, split) in enumerate(_plan(constant, len(value))):
        merged = []
        for index, op in enumerate(ops):
            reg_name = f"{name}_l{level}_{index}"
            if op[0] == "pass":
                _, i, _, bound = op
                total = terms[i]
                if split:
                    total = register(m, total, enable, f"{reg_name}_wait")
            else:
                _, i, j, _, bound, at = op
                total = _pair(m, terms[i], terms[j], at, bound.bit_length(), split=split,
                              enable=enable, name=reg_name)
            merged.append(register(m, narrow(total, bound.bit_length()), enable, reg_name))
        terms = merged
    return narrow(terms[0], width)


def _pair(m, a, b, at, width, *, split, enable, name):
    """``a + b`` (unsigned, below ``2**width``), with ``b`` zero below bit ``at``: ``a``'s bits
    there pass, and one carry chain covers the bits from ``at`` up, in one column or, with
    ``split``, two."""
    chain = width - at
    x, y = narrow(a[at:], chain), narrow(b[at:], chain)
    half = chain // 2 if split else chain
    low = x[:half] + y[:half]
    if split:
        staged = register(m, Cat(low, x[half:], y[half:], narrow(a, at)), enable,
                          f"{name}_low")
        x_high = staged[half + 1:chain + 1]
        y_high = staged[chain + 1:2 * chain - half + 1]
        high = carry_add(m, x_high, y_high, staged[half], f"{name}_high")
        low = Cat(staged[:half], high[:chain - half])
        below = staged[2 * chain - half + 1:]
    else:
        low = low[:chain]
        below = narrow(a, at)
    return Cat(below, low)
