"""The test-bench kit of an emitted lobe unit: its self-checking bench, golden files and core.

:func:`kit_files` builds the files of ``fxshade verilog --testbench --fusesoc`` from a
unit and its sidecar; :func:`write_kit` writes them next to the unit's Verilog.
"""

import os

from fxshade.hdl.export import as_unit
from fxshade.sim.verify.fusesoc import core_file
from fxshade.sim.verify.testbench import testbench as make_testbench
from fxshade.sim.verify.vectors import atomic_files

__all__ = ["unit_vectors", "kit_files", "write_kit"]


def unit_vectors(unit, count, seed):
    """``(inputs, expected)`` for :func:`fxshade.sim.verify.testbench.testbench`: ``count``
    of the unit's random inputs (:meth:`~fxshade.hdl.unit.Unit.random_inputs`, most where
    the output is non-zero) and its model's outputs for them."""
    inputs = as_unit(unit).random_inputs(count, seed)
    return inputs, as_unit(unit).evaluate(inputs)


def kit_files(unit, sidecar, verilog_name, *, testbench=True, fusesoc=False, count=1000,
              seed=1, backpressure=0.3, gaps=0.2):
    """The kit's files, ``{filename: text}``, for ``unit`` and its ``sidecar``.

    Parameters
    ----------
    unit : Unit or DatapathConfig
        The unit (its model gives the expected outputs); a configuration stands for its lobe.
    sidecar : dict
        Its sidecar, from :func:`fxshade.hdl.export.verilog`.
    verilog_name : str
        The file name of the unit's Verilog, which the core file names.
    testbench : bool
        Include the bench ``<top>_tb.v`` and its ``<top>_<field>.hex`` files.
    fusesoc : bool
        Include the core ``<stem of verilog_name>.core``.
    count : int
        Random vectors in the bench, >= 1.
    seed : int
        Seed in [0, 2**32) of the vectors and of the bench's stalls and gaps.
    backpressure, gaps : float
        See :func:`fxshade.sim.verify.testbench.testbench`.

    Raises
    ------
    ValueError
        If ``count`` or ``seed`` is out of range.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an int >= 1, not {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 1 << 32:
        raise ValueError(f"seed must be an int in [0, 2**32), not {seed!r}")
    files = {}
    if testbench:
        inputs, expected = unit_vectors(unit, count, seed)
        files.update(make_testbench(sidecar, inputs, expected, backpressure=backpressure,
                                    gaps=gaps, seed=seed))
    if fusesoc:
        stem = os.path.splitext(verilog_name)[0]
        files[f"{stem}.core"] = core_file(sidecar, verilog_name, list(files))
    return files


def write_kit(unit, sidecar, verilog_path, *, testbench=True, fusesoc=False, count=1000,
              seed=1):
    """Write :func:`kit_files` into the folder of ``verilog_path``, all or none.

    Returns
    -------
    list of str
        Lines that say what was written.
    """
    folder, verilog_name = os.path.split(verilog_path)
    files = kit_files(unit, sidecar, verilog_name, testbench=testbench, fusesoc=fusesoc,
                      count=count, seed=seed)
    paths = [os.path.join(folder, name) for name in files]
    with atomic_files(paths) as handles:
        for handle, text in zip(handles, files.values()):
            handle.write(text)
    lines = []
    bench = [path for path in paths if path.endswith("_tb.v")]
    hexes = [path for path in paths if path.endswith(".hex")]
    cores = [path for path in paths if path.endswith(".core")]
    if bench:
        lines.append(f"wrote {bench[0]}: self-checking test bench {sidecar['top']}_tb, {count} "
                     f"vectors (seed {seed}); golden files {', '.join(hexes)}")
    if cores:
        lines.append(f"wrote {cores[0]}: FuseSoC core, targets default, lint"
                     + (", sim" if bench else ""))
    return lines
