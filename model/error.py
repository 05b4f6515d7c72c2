"""Error of the datapath against the exact real value of its function, in output ULPs."""

import functools
from dataclasses import dataclass

import numpy as np

from .config import DatapathConfig
from .datapath import evaluate
from .reference import seed_exact

__all__ = ["ErrorBound", "error_ulp", "error_bound", "lit_inputs", "lit_lengths",
           "check_measurable", "enumerable", "EXHAUSTIVE_LIMIT", "MARGIN_BITS"]


#: :func:`error_bound` enumerates every input when at most this many of them are lit (t > 0):
#: about a minute of work on one core.
EXHAUSTIVE_LIMIT = 1 << 31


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
        How many (cos, n) pairs the figures cover.
    evaluated : int
        How many of them were evaluated (the others equal one of those, or are dark).
    exhaustive : bool
        Whether these were every pair of the input space (then ``max_ulp`` is a proof, not an
        estimate).
    """
    max_ulp: float
    mean_ulp: float
    worst_cos_code: int
    worst_n_code: int
    inputs: int
    evaluated: int
    exhaustive: bool

    @property
    def faithful(self):
        """Whether every output is within one LSB of the exact value."""
        return self.max_ulp < 1.0

    def to_dict(self):
        return {"max_ulp": self.max_ulp, "mean_ulp": self.mean_ulp,
                "worst_cos_code": self.worst_cos_code, "worst_n_code": self.worst_n_code,
                "inputs": self.inputs, "evaluated": self.evaluated,
                "exhaustive": self.exhaustive,
                "faithful": self.faithful}


#: The error is measured in ``float64``: the output word and t's full precision must leave
#: this many bits of margin below the 53 of a double, so that rounding noise stays under
#: ``2**-MARGIN_BITS`` ulp.
MARGIN_BITS = 11


def check_measurable(config):
    """Raise a ValueError unless ``float64`` measures the configuration's error to
    ``2**-MARGIN_BITS`` ulp: ``out.word_bits`` and ``cos.frac_bits + n.frac_bits + k`` at most
    ``53 - MARGIN_BITS``."""
    limit = 53 - MARGIN_BITS
    if config.out.fmt.word_bits > limit:
        raise ValueError(f"the error of an output of {config.out.fmt.word_bits} bits cannot be "
                         f"measured in float64: out.word_bits must be at most {limit}")
    if config.t_full_format.frac_bits > limit:
        raise ValueError(f"the error cannot be measured in float64 when t has "
                         f"{config.t_full_format.frac_bits} exact fraction bits: "
                         f"cos.frac_bits + n.frac_bits + squarings must be at most {limit}")


def error_ulp(cos_code, n_code=None, config=None):
    """``|y - exact|`` in output LSBs, elementwise, for the given inputs.

    Raises
    ------
    ValueError
        If ``float64`` cannot resolve the error (see :func:`check_measurable`).
    """
    config = DatapathConfig() if config is None else config
    check_measurable(config)
    y = config.out.fmt.to_float(evaluate(cos_code, n_code, config))
    return np.abs(y - seed_exact(cos_code, n_code, config)) * (1 << config.out.fmt.frac_bits)


def _n_codes(config):
    if config.n_const is not None:
        return np.array([config.n_const], dtype=np.int64)
    return config.n.codes()


def lit_lengths(config, n_codes):
    """For each n code, how many d codes keep t > 0 (d = 0, 1, ... up to that count - 1).

    Beyond them ``d n`` reaches 1.0 at t's full precision, t clamps to 0 and the output is
    exactly 0.
    """
    n_codes = np.asarray(n_codes, dtype=np.int64)
    one_t = config.t_full_format.one
    one_c = config.cos.one
    return np.where(n_codes > 0,
                    np.minimum(one_c, (one_t - 1) // np.maximum(n_codes, 1)), one_c) + 1


def lit_inputs(config):
    """How many inputs with 0 <= c <= 1 have t > 0: the work of an exhaustive bound."""
    return int(lit_lengths(config, _n_codes(config)).sum())


def _lit_pairs(config, n_block, lengths=None):
    """Every (d, n) with ``t > 0`` for the n codes of ``n_block``, as ``(d, n)`` arrays.

    Where ``t = 0`` (``d n >= 1.0`` at t's full precision) the output is exactly 0 and so is
    the exact value: those inputs have no error and need not be evaluated. ``lengths`` is
    :func:`lit_lengths` of the block, if known.
    """
    if lengths is None:
        lengths = lit_lengths(config, n_block)
    n = np.repeat(n_block, lengths)
    # d counts 0, 1, ... within each n's run.
    starts = np.cumsum(lengths) - lengths
    d = np.arange(len(n), dtype=np.int64)
    d -= np.repeat(starts, lengths)
    return d, n


def _lit_inputs(config, n_block, lengths):
    """The ``(cos, n)`` codes of :func:`_lit_pairs` (``cos = 1 - d``), built by two running
    sums: within each n's run cos steps down by one from 1.0; at a run's start n steps to
    the next code and cos back up to 1.0."""
    size = int(lengths.sum())
    starts = (np.cumsum(lengths) - lengths)[1:]
    n = np.zeros(size, dtype=np.int64)
    n[0] = n_block[0]
    n[starts] = np.diff(n_block)
    np.cumsum(n, out=n)
    cos = np.full(size, -1, dtype=np.int64)
    cos[0] = config.cos.one
    cos[starts] = lengths[:-1] - 1
    np.cumsum(cos, out=cos)
    return cos, n


def _block_error(cos, n, config):
    """:func:`error_ulp` of lit inputs (``0 <= cos <= 1``), the same values computed a
    cache-sized chunk at a time after one :func:`~fxshade.model.evaluate` call."""
    from .datapath import CHUNK
    y = evaluate(cos, n, config)
    err = np.empty(y.size, dtype=np.float64)
    frac = config.out.fmt.frac_bits
    scale = float(1 << frac)
    for start in range(0, y.size, CHUNK):
        out = err[start:start + CHUNK]
        np.ldexp(y[start:start + CHUNK].astype(np.float64), -frac, out=out)
        np.subtract(out, seed_exact(cos[start:start + CHUNK], n[start:start + CHUNK], config),
                    out=out)
        np.abs(out, out=out)
        np.multiply(out, scale, out=out)
    return err


def enumerable(config, limit=EXHAUSTIVE_LIMIT):
    """Whether :func:`error_bound` enumerates every input of ``config`` (at most ``limit`` of
    them lit), rather than sampling."""
    return config.n.word_bits <= 40 and lit_inputs(config) <= limit


@functools.lru_cache(maxsize=64)
def error_bound(config=None, *, limit=EXHAUSTIVE_LIMIT, samples=1 << 24, seed=0,
                stop_at=None):
    """Measure a configuration's error against the exact function.

    When at most ``limit`` inputs are lit (:func:`lit_inputs`), every cos code (those outside
    [0, 1] included) is paired with every n code. Codes below 0 and above 1.0 clamp to the same
    ``d = 1 - c`` as 0 and 1.0, and wherever ``t = 0`` both the output and the exact value
    are 0; so the lit inputs ``0 <= c <= 1, t > 0`` are evaluated and every other input is
    counted with the error of the input it equals. ``tests/test_model_error.py`` checks this
    against a literal enumeration of every input of the default configuration.

    Otherwise ``samples`` pairs are drawn uniformly with the given ``seed``.

    With ``stop_at``, an enumeration stops after the first block of inputs (a few million)
    whose largest error reaches ``stop_at`` ulp: the result then covers the inputs evaluated
    so far, ``exhaustive`` is False and ``max_ulp >= stop_at`` (a refutation, as a search
    needs). If no block reaches it, the result is the same as without ``stop_at``.

    Returns
    -------
    ErrorBound
    """
    config = DatapathConfig() if config is None else config
    check_measurable(config)
    n_count = 1 if config.n_const is not None else 1 << config.n.word_bits
    total = (1 << config.cos.word_bits) * n_count
    worst = (-1.0, 0, 0)
    total_error = 0.0
    count = evaluated = 0
    if enumerable(config, limit):
        one = config.cos.one
        # How many cos codes share d = 0 (c >= 1) and d = 1 (c <= 0).
        weight_top = config.cos.max_code - one + 1
        weight_bottom = 1 - config.cos.min_code
        n_codes = _n_codes(config)
        # Blocks of n codes of about 4 M lit pairs each.
        ends = np.cumsum(lit_lengths(config, n_codes))
        cuts = np.searchsorted(ends, np.arange(1, ends[-1] // (1 << 22) + 1) * (1 << 22))
        bounds = np.unique(np.concatenate([[0], np.minimum(cuts + 1, len(n_codes)),
                                            [len(n_codes)]]))
        for start, stop in zip(bounds[:-1], bounds[1:]):
            block = n_codes[start:stop]
            lengths = lit_lengths(config, block)
            cos, n = _lit_inputs(config, block, lengths)
            err = _block_error(cos, n, config)
            index = int(np.argmax(err))
            if err[index] > worst[0]:
                worst = (float(err[index]), int(cos[index]), int(n[index]))
            # Each n's run starts at d = 0; a run that reaches d = 1 (c = 0) ends there.
            ends = np.cumsum(lengths)
            weights = np.ones(err.size, dtype=np.int64)
            weights[ends - lengths] = weight_top
            weights[ends[lengths == one + 1] - 1] = weight_bottom
            total_error += float(np.dot(err, weights))
            evaluated += err.size
            count += err.size + (weight_top - 1) * len(block) \
                + (weight_bottom - 1) * int(np.count_nonzero(lengths == one + 1))
            if stop_at is not None and worst[0] >= stop_at:
                break
        else:
            count = total
        exhaustive = count == total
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
            evaluated += size
        exhaustive = False
    return ErrorBound(max_ulp=worst[0], mean_ulp=total_error / count,
                      worst_cos_code=worst[1], worst_n_code=worst[2], inputs=count,
                      evaluated=evaluated, exhaustive=exhaustive)
