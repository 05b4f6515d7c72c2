"""How far the lighting unit is from real arithmetic, in output LSBs.

Two separate questions:

* :func:`lighting_error_bound`: the bit-accurate unit against the float64 reference of the
  same formula (exact normalization and dot products, the seed lobe in real arithmetic),
  measured over the corner fragments and random ones: the *implementation* error. The unit is
  faithful when every channel stays below 1 LSB. The input space (hundreds of bits) cannot be
  enumerated, so the bound is a measured maximum over a stated set, not a proof.
* :func:`blinn_phong_gap`: the seed lobe (real arithmetic) against the true Blinn-Phong
  ``cos**n``, both with the configuration's normalization, per ``n``: the *approximation*
  error of the formula itself, which no width removes.
"""

from dataclasses import dataclass

import numpy as np

from .fragments import corner_fragments, random_fragments
from .lighting import CHANNELS, LightingConfig, lighting_evaluate, lighting_reference
from .reference import lyon

__all__ = ["LightingErrorBound", "lighting_error_bound", "blinn_phong_gap"]


@dataclass(frozen=True)
class LightingErrorBound:
    """The measured error of a lighting configuration.

    Attributes
    ----------
    fragments : int
        Fragments measured: ``corners`` corner fragments and the rest random.
    corners : int
    seed : int
        Seed of the random fragments (:func:`fxshade.model.fragments.random_fragments`).
    max_lsb : dict
        ``{channel: largest |out - reference|}``, in output LSBs.
    mean_lsb : dict
        ``{channel: mean |out - reference|}``.
    worst : dict
        The input codes of the fragment with the largest error.
    """
    fragments: int
    corners: int
    seed: int
    max_lsb: dict
    mean_lsb: dict
    worst: dict

    @property
    def max(self):
        """The largest error over the channels."""
        return max(self.max_lsb.values())

    @property
    def faithful(self):
        """Every channel within 1 LSB of the reference on every fragment measured."""
        return self.max < 1.0

    @property
    def how(self):
        return (f"measured over {self.fragments:,} fragments ({self.corners} corners, the rest "
                f"random, seed {self.seed}) against the float64 reference of the same formula")

    def to_dict(self):
        return {"fragments": self.fragments, "corners": self.corners, "seed": self.seed,
                "max_lsb": self.max_lsb, "mean_lsb": self.mean_lsb, "max": self.max,
                "faithful": self.faithful, "worst": self.worst, "how": self.how}


def lighting_error_bound(config=None, count=1_000_000, seed=0, *, chunk=1 << 18, threads=None):
    """The error of ``config`` over its corner fragments and ``count`` random ones.

    Raises
    ------
    ValueError
        For a count below 0.
    """
    config = LightingConfig() if config is None else config
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ValueError(f"count must be an int >= 0, not {count!r}")
    corners = corner_fragments(config)
    blocks = [corners]
    done = 0
    block_seed = seed
    while done < count:
        size = min(chunk, count - done)
        blocks.append(random_fragments(config, size, block_seed))
        block_seed += 1
        done += size
    total = {c: 0.0 for c in CHANNELS}
    largest = {c: -1.0 for c in CHANNELS}
    worst, worst_error = None, -1.0
    fragments = 0
    for inputs in blocks:
        got = lighting_evaluate(inputs, config, threads=threads)
        want = lighting_reference(inputs, config)
        errors = {c: np.abs(got[c] - want[c]) for c in CHANNELS}
        fragments += len(inputs["n"])
        for c in CHANNELS:
            total[c] += float(errors[c].sum())
            largest[c] = max(largest[c], float(errors[c].max()))
        combined = np.max([errors[c] for c in CHANNELS], axis=0)
        index = int(np.argmax(combined))
        if combined[index] > worst_error:
            worst_error = float(combined[index])
            worst = {name: int(codes[index]) for name, codes in inputs.items()}
    return LightingErrorBound(fragments, len(corners["n"]), seed, largest,
                              {c: total[c] / fragments for c in CHANNELS}, worst)


def blinn_phong_gap(config=None, n_values=None, samples=20001):
    """The seed lobe against ``cos**n``, with the configuration's normalization, per ``n``.

    For each ``n``, over ``samples`` cosines uniform in [0, 1], the largest ``|s(n) (lobe(c)
    - c**n)|`` in output LSBs (as a full-intensity specular term, before saturation) and the
    cosine where it occurs.

    Returns
    -------
    list of dict
        ``{"n", "max_lsb", "at_cos"}`` per ``n`` (default: 1, 2, 4, ... up to ``n_max``).
    """
    config = LightingConfig() if config is None else config
    if n_values is None:
        n_values = [1 << k for k in range(config.n_max.bit_length()) if 1 << k <= config.n_max]
        if n_values[-1] != config.n_max:
            n_values.append(config.n_max)
    cos = np.linspace(0.0, 1.0, samples)
    lobe = config.lobe
    rows = []
    for n in n_values:
        factor = float(lobe.normalization.factor(float(n))) if lobe.normalization.enabled \
            else 1.0
        gap = np.abs(lyon(cos, float(n), lobe.exponent) - cos ** n) * factor
        index = int(np.argmax(gap))
        rows.append({"n": int(n), "max_lsb": float(gap[index] * config.colour_max),
                     "at_cos": float(cos[index])})
    return rows
