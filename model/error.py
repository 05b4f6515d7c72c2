"""Error of the datapath against the exact real value of its function, in output ULPs."""

import functools
from dataclasses import dataclass

import numpy as np

from .config import DatapathConfig
from .datapath import evaluate
from .reference import seed_exact

__all__ = ["ErrorBound", "error_ulp", "error_bound", "EXHAUSTIVE_LIMIT"]


#: Input spaces up to this many (cos, n) pairs are enumerated completely by :func:`error_bound`.
EXHAUSTIVE_LIMIT = 1 << 30


@dataclass(frozen=True)
class ErrorBound:
    """The measured error of a configuration against the exact function.

    Attributes
    ----------
    max_ulp, mean_ulp : float
        Largest and mean absolute error, in output LSBs.
    worst_cos_code, worst_n_code : int
        An input where ``max_ulp`` is reached.
    inputs : int
        How many (cos, n) pairs were evaluated.
    exhaustive : bool
        Whether these were every pair of the input space (then ``max_ulp`` is a proof, not an
        estimate).
    """
    max_ulp: float
    mean_ulp: float
    worst_cos_code: int
    worst_n_code: int
    inputs: int
    exhaustive: bool

    @property
    def faithful(self):
        """Whether every output is within one LSB of the exact value."""
        return self.max_ulp < 1.0

    def to_dict(self):
        return {"max_ulp": self.max_ulp, "mean_ulp": self.mean_ulp,
                "worst_cos_code": self.worst_cos_code, "worst_n_code": self.worst_n_code,
                "inputs": self.inputs, "exhaustive": self.exhaustive,
                "faithful": self.faithful}


def error_ulp(cos_code, n_code=None, config=None):
    """``|y - exact|`` in output LSBs, elementwise, for the given inputs."""
    config = DatapathConfig() if config is None else config
    y = config.out.fmt.to_float(evaluate(cos_code, n_code, config))
    return np.abs(y - seed_exact(cos_code, n_code, config)) * (1 << config.out.fmt.frac_bits)


def _n_codes(config):
    if config.n_const is not None:
        return np.array([config.n_const], dtype=np.int64)
    return config.n.codes()


@functools.lru_cache(maxsize=64)
def error_bound(config=None, *, limit=EXHAUSTIVE_LIMIT, samples=1 << 24, seed=0):
    """Measure a configuration's error against the exact function.

    Every cos code (those outside [0, 1] included) is paired with every n code when there are
    at most ``limit`` pairs; otherwise ``samples`` pairs are drawn uniformly with the given
    ``seed``, every cos code in [0, 1] and every n code at least once where they fit.

    Returns
    -------
    ErrorBound
    """
    config = DatapathConfig() if config is None else config
    cos_codes = config.cos.codes() if config.cos.word_bits <= 40 else None
    n_codes = _n_codes(config) if config.n.word_bits <= 40 else None
    total = (1 << config.cos.word_bits) * (1 if config.n_const is not None
                                           else 1 << config.n.word_bits)
    worst = (-1.0, 0, 0)
    total_error = 0.0
    count = 0
    if total <= limit:
        block = max(1, (1 << 22) // len(cos_codes))
        for start in range(0, len(n_codes), block):
            n_block = n_codes[start:start + block]
            cos_grid, n_grid = np.meshgrid(cos_codes, n_block, indexing="ij", copy=False)
            err = error_ulp(cos_grid, n_grid, config)
            index = int(np.argmax(err))
            if err.flat[index] > worst[0]:
                worst = (float(err.flat[index]), int(cos_grid.flat[index]),
                         int(n_grid.flat[index]))
            total_error += float(err.sum())
            count += err.size
        exhaustive = True
    else:
        rng = np.random.default_rng(seed)
        one = config.cos.one
        for start in range(0, samples, 1 << 22):
            size = min(1 << 22, samples - start)
            cos = rng.integers(max(config.cos.min_code, -one), min(config.cos.max_code, 2 * one),
                               size=size, endpoint=True)
            if config.n_const is not None:
                n = np.full(size, config.n_const, dtype=np.int64)
            else:
                n = rng.integers(0, config.n.max_code, size=size, endpoint=True)
            err = error_ulp(cos, n, config)
            index = int(np.argmax(err))
            if err[index] > worst[0]:
                worst = (float(err[index]), int(cos[index]), int(n[index]))
            total_error += float(err.sum())
            count += size
        exhaustive = False
    return ErrorBound(max_ulp=worst[0], mean_ulp=total_error / count,
                      worst_cos_code=worst[1], worst_n_code=worst[2], inputs=count,
                      exhaustive=exhaustive)
