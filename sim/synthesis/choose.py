"""The final choice of :func:`fxshade.model.sizing.design` by synthesized cost.

The search ranks candidates by a model of their cost (DSP blocks at the target's operand
widths, then multiplier input bits). Given a target, the few cheapest proven candidates are
synthesized with Yosys and the one with the fewest DSP blocks, then the fewest LUTs + FFs,
wins.
"""

import os
from dataclasses import dataclass, replace

from fxshade.hdl.export import verilog
from fxshade.sim.synthesis.synth import default_device, synthesize

__all__ = ["SynthesizedChoice", "choose_by_synthesis"]


@dataclass(frozen=True)
class SynthesizedChoice:
    """The winner of :func:`choose_by_synthesis`, with every candidate's resources."""
    result: object  #: the :class:`~fxshade.model.sizing.SizingResult` chosen
    resources: dict  #: luts, carry, ffs, dsps of the winner
    tried: tuple  #: ``(SizingResult, resources)`` for every candidate synthesized


def _resources(synth):
    return {"luts": synth.luts, "carry": synth.carry, "ffs": synth.ffs, "dsps": synth.dsps}


def choose_by_synthesis(result, target, workdir, progress=None, step=None, pipeline=None):
    """Synthesize ``result`` and its alternatives for ``target``; return the cheapest.

    Parameters
    ----------
    result : SizingResult
        From :func:`~fxshade.model.sizing.design` with ``alternatives >= 1``.
    target : str
        ``ecp5``, ``ice40`` or ``xilinx`` (Yosys only; no place and route).
    workdir : path
        One sub-folder per candidate holds the tools' inputs and logs.
    progress : callable, optional
        Receives a message before each tool run (default: a line on stderr).
    step : callable, optional
        Called as ``step(done, total)`` after each candidate is synthesized.
    pipeline : Pipeline, optional
        The register placement and multiplier mapping every candidate is built with (the
        search does not depend on it); default: the candidates' own.
    """
    device = default_device(target)
    tried = []
    candidates = (result,) + tuple(result.alternatives)
    for index, candidate in enumerate(candidates):
        if pipeline is not None:
            candidate = replace(candidate, config=candidate.config.replace(pipeline=pipeline))
        text, sidecar = verilog(candidate.config, name="fxshade_lobe")
        kwargs = {} if progress is None else {"progress": progress}
        synth = synthesize(text, sidecar["top"], device, os.path.join(workdir, f"c{index}"),
                           latency_cycles=sidecar["latency_cycles"], place_and_route=False,
                           **kwargs)
        tried.append((candidate, _resources(synth)))
        if step is not None:
            step(len(tried), len(candidates))
    best, resources = min(tried, key=lambda item: (item[1]["dsps"],
                                                   item[1]["luts"] + item[1]["ffs"]))
    return SynthesizedChoice(result=replace(best, alternatives=()), resources=resources,
                             tried=tuple(tried))
