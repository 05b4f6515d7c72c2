"""Error metrics of a configuration: quantization against the exact seed function, and
approximation against float Blinn ``cos^n``, side by side with Schlick's and Lyon's lobes.

Input sampling, stated once:

* **Quantization** (:func:`quantization_error`). Every input, as
  :func:`~fxshade.model.error_bound` enumerates it (the lit inputs ``0 <= c <= 1, t > 0``
  evaluated, every other input equal to one of them or exactly 0), when there are at most
  ``budget`` lit inputs; otherwise a stated sample of the lit inputs of every n code.
* **Approximation** (:func:`approximation_error`). The exponents given (integers by default),
  each with every cos code in [0, 1] when there are at most ``max_cos_codes`` + 1 of them,
  otherwise ``max_cos_codes`` + 1 codes at a regular stride with a seeded jitter (1.0
  included). RMS is over these pairs, so uniform in ``c`` in [0, 1] and in the exponents
  given. The float lobes are evaluated at the same real cosines as the unit.
"""

from dataclasses import dataclass

import numpy as np

from .config import DatapathConfig
from .error import ErrorBound, error_bound, error_ulp, lit_inputs, lit_lengths
from .datapath import evaluate
from .reference import blinn, lyon, schlick, seed

__all__ = ["APPROXIMATIONS", "ApproximationError", "quantization_error", "approximation_error",
           "cos_sample", "default_exponents", "support_sizes", "QUANTIZATION_BUDGET"]


#: Pairs of the support evaluated at most by :func:`quantization_error` before it samples.
QUANTIZATION_BUDGET = 1 << 24

#: The lobes compared with float Blinn: ``unit`` is the bit-accurate datapath.
APPROXIMATIONS = {
    "unit": None,
    "seed": seed,
    "schlick": schlick,
    "lyon-8": lambda c, n: lyon(c, n, 8),
    "lyon-32": lambda c, n: lyon(c, n, 32),
}

_BLOCK = 1 << 22


def default_exponents(config):
    """The integer exponents 1 to ``min(1000, n max)`` as codes of ``config.n``."""
    top = min(1000.0, config.n.max_value)
    values = np.arange(1.0, np.floor(top) + 1.0)
    return config.n.quantize(values)


def support_sizes(config, n_codes):
    """How many cos codes, from c = 1 down, are lit (``t > 0``), for each n code: the
    :func:`~fxshade.model.error.lit_lengths` of the configuration."""
    return lit_lengths(config, n_codes)


def quantization_error(config=None, *, budget=QUANTIZATION_BUDGET, seed=0):
    """The unit's error against :func:`~fxshade.model.seed_exact`, in output LSBs.

    Parameters
    ----------
    config : DatapathConfig, optional
    budget : int
        When at most this many inputs are lit (:func:`~fxshade.model.lit_inputs`), this is
        :func:`~fxshade.model.error_bound`: every input, exhaustively. Otherwise every n code
        gets its 64 lit codes nearest ``c = 1``, its last lit code and a seeded uniform
        sample of the others, ``budget / n codes`` in all (at least 128).
    seed : int
        Seed of the sample.

    Returns
    -------
    ErrorBound
        ``mean_ulp`` is over every input of the configuration, as :func:`error_bound`
        defines it (estimated, each sampled code standing for the codes it was drawn from,
        when ``exhaustive`` is false).
    """
    config = DatapathConfig() if config is None else config
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1024:
        raise ValueError(f"budget must be an int >= 1024, not {budget!r}")
    if lit_inputs(config) <= budget:
        return error_bound(config, limit=budget)
    n_codes = (np.array([config.n_const], dtype=np.int64) if config.n_const is not None
               else config.n.codes())
    one = config.cos.one
    # Codes above 1.0 and below 0 clamp to the inputs d = 0 and d = one.
    weight_top = config.cos.max_code - one + 1
    weight_bottom = 1 - config.cos.min_code
    sizes = support_sizes(config, n_codes)
    per_n = max(128, budget // len(n_codes))
    rng = np.random.default_rng(seed)
    worst = (-1.0, 0, 0)
    total_error = 0.0
    evaluated = 0
    pending = []

    def flush():
        nonlocal worst, total_error, evaluated
        d = np.concatenate([p[0] for p in pending])
        n = np.concatenate([p[1] for p in pending])
        weight = np.concatenate([p[2] for p in pending])
        pending.clear()
        cos = one - d
        err = error_ulp(cos, n, config)
        index = int(np.argmax(err))
        if err[index] > worst[0]:
            worst = (float(err[index]), int(cos[index]), int(n[index]))
        weight = weight * np.where(d == 0, weight_top, np.where(d == one, weight_bottom, 1))
        total_error += float(np.dot(err, weight))
        evaluated += err.size

    queued = 0
    for n_code, size in zip(n_codes, sizes):
        size = int(size)
        if size <= per_n:
            d = np.arange(size, dtype=np.int64)
            weight = np.ones(size)
        else:
            # The last lit code is kept too: when it is c = 0 it stands for every code below.
            tail = np.sort(rng.integers(64, size - 1, per_n - 65))
            tail = tail[np.concatenate([[True], tail[1:] != tail[:-1]])]
            d = np.concatenate([np.arange(64, dtype=np.int64), tail, [size - 1]])
            weight = np.concatenate([np.ones(64), np.full(len(tail), (size - 65) / len(tail)),
                                     [1.0]])
        pending.append((d, np.full(len(d), n_code, dtype=np.int64), weight))
        queued += len(d)
        if queued >= _BLOCK:
            flush()
            queued = 0
    if pending:
        flush()
    inputs = (config.cos.max_code - config.cos.min_code + 1) * len(n_codes)
    return ErrorBound(max_ulp=worst[0], mean_ulp=total_error / inputs,
                      worst_cos_code=worst[1], worst_n_code=worst[2], inputs=inputs,
                      evaluated=evaluated, exhaustive=False)


def cos_sample(config, max_cos_codes=1 << 16, seed=0):
    """The cos codes in [0, 1] that :func:`approximation_error` uses, and whether all.

    Returns
    -------
    (ndarray of int64, bool)
    """
    if isinstance(max_cos_codes, bool) or not isinstance(max_cos_codes, int) \
            or max_cos_codes < 16:
        raise ValueError(f"max_cos_codes must be an int >= 16, not {max_cos_codes!r}")
    one = config.cos.one
    if one <= max_cos_codes:
        return np.arange(one + 1, dtype=np.int64), True
    stride = one // max_cos_codes
    rng = np.random.default_rng(seed)
    codes = np.arange(max_cos_codes, dtype=np.int64) * stride
    codes += rng.integers(0, stride, size=max_cos_codes)
    return np.append(codes, one), False


@dataclass(frozen=True)
class ApproximationError:
    """The error of a lobe against float Blinn ``K(n) cos^n`` over a stated sample.

    Attributes
    ----------
    lobe : str
    max_abs, rms : float
        Largest and root-mean-square absolute error.
    max_rel_core50, max_rel_core10 : float
        Largest relative error where ``cos^n >= 0.5`` and where ``cos^n >= 0.1``.
    worst_n, worst_cos : float
        Where ``max_abs`` is reached.
    inputs : int
        Pairs (c, n) compared.
    all_cos_codes : bool
        Whether every cos code in [0, 1] was used.
    """
    lobe: str
    max_abs: float
    rms: float
    max_rel_core50: float
    max_rel_core10: float
    worst_n: float
    worst_cos: float
    inputs: int
    all_cos_codes: bool

    def to_dict(self):
        return dict(self.__dict__)


def approximation_error(lobe="unit", config=None, *, n_codes=None, max_cos_codes=1 << 16,
                        seed=0):
    """Compare a lobe with float Blinn ``cos^n`` (see the module notes for the sampling).

    Parameters
    ----------
    lobe : str
        One of :data:`APPROXIMATIONS`. ``unit`` is the bit-accurate datapath; its output is
        compared with ``K(n) cos^n``, ``K`` being the configuration's normalization factor
        (1 without one). The float lobes are unnormalized and compared with ``cos^n``.
    config : DatapathConfig, optional
        Gives the cos codes (and, for ``unit``, the datapath).
    n_codes : array_like of int, optional
        Codes of ``config.n``; :func:`default_exponents` by default.
    max_cos_codes : int
        See :func:`cos_sample`.

    Returns
    -------
    ApproximationError
    """
    if lobe not in APPROXIMATIONS:
        raise ValueError(f"lobe must be one of {', '.join(APPROXIMATIONS)}, not {lobe!r}")
    config = DatapathConfig() if config is None else config
    n_codes = default_exponents(config) if n_codes is None else np.asarray(n_codes,
                                                                           dtype=np.int64)
    if n_codes.size == 0 or n_codes.min() < 0 or n_codes.max() > config.n.max_code:
        raise ValueError(f"n_codes must be a non-empty set of codes in [0, "
                         f"{config.n.max_code}]")
    cos_codes, every = cos_sample(config, max_cos_codes, seed)
    c = config.cos.to_float(cos_codes)
    n_values = config.n.to_float(n_codes)
    norm = config.normalization
    max_abs, worst, sq_sum, rel50, rel10 = -1.0, (0.0, 0.0), 0.0, 0.0, 0.0
    block = max(1, _BLOCK // len(c))
    for start in range(0, len(n_codes), block):
        n_block = n_values[start:start + block, None]
        reference = blinn(c[None, :], n_block)
        if lobe == "unit":
            y = config.out.fmt.to_float(evaluate(cos_codes[None, :],
                                                 n_codes[start:start + block, None], config))
            scale = norm.factor(n_block) if norm.enabled else np.ones_like(n_block)
        else:
            y = APPROXIMATIONS[lobe](c[None, :], n_block)
            scale = np.ones_like(n_block)
        err = np.abs(y - scale * reference)
        index = np.unravel_index(int(np.argmax(err)), err.shape)
        if err[index] > max_abs:
            max_abs = float(err[index])
            worst = (float(n_block[index[0], 0]), float(c[index[1]]))
        sq_sum += float(np.einsum("ij,ij->", err, err))
        core = reference >= 0.1
        rel = err[core] / (scale * reference)[core]
        rel50 = max(rel50, float(rel[reference[core] >= 0.5].max(initial=0.0)))
        rel10 = max(rel10, float(rel.max(initial=0.0)))
    inputs = len(c) * len(n_codes)
    return ApproximationError(lobe=lobe, max_abs=max_abs, rms=float(np.sqrt(sq_sum / inputs)),
                              max_rel_core50=rel50, max_rel_core10=rel10, worst_n=worst[0],
                              worst_cos=worst[1], inputs=inputs, all_cos_codes=every)
