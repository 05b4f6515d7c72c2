"""Throughput of the bit-accurate model against float ``np.power`` and the fxpmath twin.

Every contender runs in the same process on the same inputs; the ratios are what matters,
since the machines are noisy. Each is timed as the best of a few repetitions.
"""

import time
from dataclasses import dataclass

import numpy as np

from fxshade.model import DatapathConfig, evaluate
from fxshade.model.twin import evaluate_fxp
from fxshade.sim.verify.vectors import random_inputs

__all__ = ["BenchResult", "run_bench", "uniform_inputs", "DISTRIBUTIONS", "DISTRIBUTION_WORDS"]


@dataclass(frozen=True)
class BenchResult:
    """Evaluations per second of each contender, keyed by name."""
    count: int
    distribution: str
    rates: dict

    def ratio(self, numerator, denominator):
        return self.rates[numerator] / self.rates[denominator]


def _best_rate(function, count, repeat):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return count / best


def uniform_inputs(config, count, seed):
    """cos codes uniform over [0, 1.0] and n codes uniform over the format (or n_const)."""
    rng = np.random.default_rng(seed)
    cos = rng.integers(0, config.cos.one, size=count, endpoint=True)
    if config.n_const is not None:
        return cos, np.full(count, config.n_const, dtype=np.int64)
    return cos, rng.integers(0, config.n.max_code, size=count, endpoint=True)


#: Input distributions of the benchmark, by name.
DISTRIBUTIONS = {"uniform": uniform_inputs, "vectors": random_inputs}


#: What each distribution is, in words (for the command's output).
DISTRIBUTION_WORDS = {
    "uniform": "cos uniform over [0, 1], n uniform over its codes",
    "vectors": "the mix of `fxshade vectors`: half where the output is non-zero, an eighth "
               "with cos outside [0, 1]",
}


def run_bench(config=None, count=1 << 22, seed=0, repeat=3, fxp_count=None,
              distribution="uniform", step=None):
    """Measure evaluations per second.

    Parameters
    ----------
    config : DatapathConfig, optional
    count : int
        Inputs (random codes from :func:`~fxshade.sim.verify.vectors.random_inputs`).
    repeat : int
        Repetitions of each timing; the best counts.
    fxp_count : int, optional
        How many of the same inputs the (slow) fxpmath twin evaluates; default all of them.
    distribution : str
        ``"uniform"`` (:func:`uniform_inputs`) or ``"vectors"`` (the mix of
        :func:`~fxshade.sim.verify.vectors.random_inputs`, half of it in the lit region, an eighth
        outside [0, 1]; ``np.power`` is faster on the clamped 0 and 1 inputs).
    step : callable, optional
        Called as ``step(done, total)`` after each contender is timed (``total`` is 4).

    Returns
    -------
    BenchResult
        Rates for ``model`` (one thread), ``model-threads`` (:func:`default_threads`
        threads), ``np.power`` (float64 ``c**n`` on the same, clamped, inputs) and
        ``fxpmath``.
    """
    config = DatapathConfig() if config is None else config
    for name, value in (("count", count), ("repeat", repeat), ("fxp_count", fxp_count)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1):
            raise ValueError(f"{name} must be an int >= 1, not {value!r}")
    if distribution not in DISTRIBUTIONS:
        raise ValueError(f"distribution must be one of {', '.join(DISTRIBUTIONS)}, "
                         f"not {distribution!r}")
    cos, n = DISTRIBUTIONS[distribution](config, count, seed)
    c = np.clip(config.cos.to_float(cos), 0.0, 1.0)
    n_float = config.n.to_float(n)
    fxp_count = count if fxp_count is None else min(fxp_count, count)
    contenders = {
        "model": (lambda: evaluate(cos, n, config, threads=1), count, repeat),
        "model-threads": (lambda: evaluate(cos, n, config), count, repeat),
        "np.power": (lambda: np.power(c, n_float), count, repeat),
        "fxpmath": (lambda: evaluate_fxp(cos[:fxp_count], n[:fxp_count], config), fxp_count, 1),
    }
    rates = {}
    for name, (function, inputs, times) in contenders.items():
        rates[name] = _best_rate(function, inputs, times)
        if step is not None:
            step(len(rates), len(contenders))
    return BenchResult(count=count, distribution=distribution, rates=rates)

