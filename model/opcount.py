"""Operation counts per evaluation of each lobe formula, kept as data.

The counts are for one evaluation with a run-time exponent n, in the cheapest straightforward
evaluation order. They show that the seed function needs no division, where Schlick needs one.
"""

from dataclasses import dataclass, fields

__all__ = ["OpCount", "OPERATION_COUNTS", "operation_count"]


@dataclass(frozen=True)
class OpCount:
    """How many operations of each kind one evaluation takes."""
    multiplications: int = 0
    squarings: int = 0
    additions: int = 0
    shifts: int = 0
    divisions: int = 0
    transcendental: int = 0
    comparisons: int = 0
    note: str = ""

    def to_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _lyon(k, note):
    # 1 - c, t = 1 - m/g; (m = (1 - c) * n); m/g is a shift; clamp t >= 0; k squarings.
    return OpCount(multiplications=1, squarings=k, additions=2, shifts=1, comparisons=1,
                   note=note)


OPERATION_COUNTS = {
    "seed": _lyon(4, "((c - 1) n/16 + 1)^16 with 4 squarings"),
    "seed-normalized": OpCount(multiplications=3, squarings=4, additions=3, shifts=1,
                               comparisons=1,
                               note="seed times (n + A) times the constant 1/B"),
    "lyon-8": _lyon(3, "max(0, 1 - (n/8)(1 - c))^8 with 3 squarings"),
    "lyon-32": _lyon(5, "max(0, 1 - (n/32)(1 - c))^32 with 5 squarings"),
    "schlick": OpCount(multiplications=1, additions=2, divisions=1,
                       note="c / (n - n c + c)"),
    "blinn-pow": OpCount(multiplications=1, transcendental=2,
                         note="cos^n as exp2(n log2 c)"),
    "blinn-square-multiply": OpCount(multiplications=9, squarings=9,
                                     note="cos^n for integer n < 1024 by square-and-multiply: "
                                          "up to 9 squarings and 9 multiplications"),
}


def operation_count(formula):
    """The :class:`OpCount` of ``formula``, one of the keys of :data:`OPERATION_COUNTS`."""
    try:
        return OPERATION_COUNTS[formula]
    except KeyError:
        raise ValueError(f"formula must be one of {', '.join(OPERATION_COUNTS)}, "
                         f"not {formula!r}") from None
