"""The test-bench kit of an emitted unit: its self-checking bench, golden files, the
behavioural models of the vendor primitives it instantiates, and its FuseSoC core.

:func:`kit_files` builds the files of ``fxshade verilog --testbench --fusesoc`` from any
unit and its sidecar; :func:`write_kit` writes them next to the unit's Verilog. A unit built
with vendor primitives (``multiplier="ecp5"``: ``MULT18X18D``, and ``LUT4`` in the lighting
unit) gets their behavioural models (:func:`fxshade.sim.verify.cosim.simulation_models`) as
files of the kit, so that the bench simulates; the core's ``lint`` and ``sim`` targets compile
them, its ``default`` target (the RTL for a synthesis flow, whose vendor library has the
primitives) does not.
"""

import os

from fxshade.hdl.export import as_unit
from fxshade.sim.verify.fusesoc import core_file
from fxshade.sim.verify.testbench import testbench as make_testbench
from fxshade.sim.verify.vectors import atomic_files

__all__ = ["unit_vectors", "model_files", "kit_files", "write_kit"]


def unit_vectors(unit, count, seed):
    """``(inputs, expected)`` for :func:`fxshade.sim.verify.testbench.testbench`: ``count``
    of the unit's random inputs (:meth:`~fxshade.hdl.unit.Unit.random_inputs`, most where
    the output is non-zero) and its model's outputs for them."""
    inputs = as_unit(unit).random_inputs(count, seed)
    return inputs, as_unit(unit).evaluate(inputs)


def model_files(verilog_text):
    """``{filename: text}`` of the behavioural models of the vendor primitives that
    ``verilog_text`` instantiates (:func:`fxshade.sim.verify.cosim.simulation_models`), in a
    fixed order; empty for plain Verilog."""
    from fxshade.sim.verify.cosim import simulation_models
    return {path.name: path.read_text(encoding="utf-8")
            for path in simulation_models(verilog_text)}


def kit_files(unit, sidecar, verilog_name, *, verilog_text=None, testbench=True, fusesoc=False,
              count=1000, seed=1, backpressure=0.3, gaps=0.2):
    """The kit's files, ``{filename: text}``, for ``unit`` and its ``sidecar``.

    Parameters
    ----------
    unit : Unit or DatapathConfig
        Any unit (its model gives the expected outputs); a configuration stands for its lobe.
    sidecar : dict
        Its sidecar, from :func:`fxshade.hdl.export.verilog`.
    verilog_name : str
        The file name of the unit's Verilog, which the core file names.
    verilog_text : str, optional
        The unit's Verilog, as :func:`fxshade.hdl.export.verilog` returned it with
        ``sidecar``: the vendor primitives it instantiates decide the model files of the kit.
        Default: exported again from ``unit`` under the name ``sidecar["top"]``.
    testbench : bool
        Include the bench ``<top>_tb.v`` and its ``<top>_<field>.hex`` files, one per input
        and output field (signed codes in two's complement of the port's width).
    fusesoc : bool
        Include the core ``<stem of verilog_name>.core``.
    count : int
        Random vectors in the bench, >= 1.
    seed : int
        Seed in [0, 2**32) of the vectors and of the bench's stalls and gaps.
    backpressure, gaps : float
        See :func:`fxshade.sim.verify.testbench.testbench`.

    Returns
    -------
    dict of str to str
        In order: the bench and its hex files (with ``testbench``), the primitives' models
        (``LUT4.v``, ``MULT18X18D.v``; with ``testbench`` or ``fusesoc``, for a unit that
        instantiates them), the core (with ``fusesoc``).

    Raises
    ------
    ValueError
        If ``count`` or ``seed`` is out of range, or ``verilog_name`` is the name of a file
        of the kit.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 1 << 32:
        raise ValueError(f"seed must be an int in [0, 2**32), not {seed!r}")
    files = {}
    models = {}
    if testbench or fusesoc:
        if verilog_text is None:
            from fxshade.hdl.export import verilog_text as export
            verilog_text = export(unit, name=sidecar["top"])
        models = model_files(verilog_text)
    if testbench:
        inputs, expected = unit_vectors(unit, count, seed)
        files.update(make_testbench(sidecar, inputs, expected, backpressure=backpressure,
                                    gaps=gaps, seed=seed, models=list(models)))
    files.update(models)
    if fusesoc:
        stem = os.path.splitext(verilog_name)[0]
        bench = [name for name in files if name not in models]
        files[f"{stem}.core"] = core_file(sidecar, verilog_name, bench,
                                          model_files=list(models))
    if os.path.basename(verilog_name) in files:
        raise ValueError(f"verilog_name {verilog_name!r} is the name of a file of the kit; "
                         f"choose another name than {', '.join(files)}")
    return files


def write_kit(unit, sidecar, verilog_path, *, verilog_text=None, testbench=True, fusesoc=False,
              count=1000, seed=1):
    """Write :func:`kit_files` into the folder of ``verilog_path``, all or none.

    Returns
    -------
    list of str
        Lines that say what was written.
    """
    folder, verilog_name = os.path.split(verilog_path)
    files = kit_files(unit, sidecar, verilog_name, verilog_text=verilog_text,
                      testbench=testbench, fusesoc=fusesoc, count=count, seed=seed)
    paths = [os.path.join(folder, name) for name in files]
    with atomic_files(paths) as handles:
        for handle, text in zip(handles, files.values()):
            handle.write(text)
    lines = []
    bench = [path for path in paths if path.endswith("_tb.v")]
    hexes = [path for path in paths if path.endswith(".hex")]
    cores = [path for path in paths if path.endswith(".core")]
    models = [path for path in paths if path not in bench + hexes + cores]
    if bench:
        lines.append(f"wrote {bench[0]}: self-checking test bench {sidecar['top']}_tb, {count} "
                     f"vectors (seed {seed}); golden files {', '.join(hexes)}")
    if models:
        lines.append(f"wrote {', '.join(models)}: behavioural simulation models of the vendor "
                     f"primitives the unit instantiates (simulate them with it; not for "
                     f"synthesis)")
    if cores:
        lines.append(f"wrote {cores[0]}: FuseSoC core, targets default, lint"
                     + (", sim" if bench else ""))
    return lines
