"""A FuseSoC core description (CAPI2 ``.core``) for an emitted unit and its test bench.

The core names the unit ``vendor:library:<top>:version`` and has up to four filesets: ``rtl``
(the unit's Verilog), ``models`` (the behavioural models of the vendor primitives it
instantiates, for a unit built with DSP primitives), ``tb`` (the test bench's Verilog) and
``vectors`` (its golden files, of file type ``user`` with ``copyto``, so that FuseSoC copies
them into the work folder where the simulator runs and the bench's relative ``$readmemh``
paths find them). Its targets:

``default``
    the RTL alone, for cores that depend on this one (a synthesis flow takes the primitives
    from its vendor library, not from the models);
``lint``
    ``verilator --lint-only -Wall`` on the RTL and the models;
``sim``
    the self-checking bench ``<top>_tb`` with the RTL and the models, in Icarus (the default
    tool, ``-g2005``) or in Verilator (``--tool verilator``: mode ``binary`` with
    ``--timing``).

With models, Verilator also gets ``-Wno-PINMISSING`` (:data:`MODEL_WAIVERS`): the unit's
instances connect only the pins of the primitives that they use.

The text is deterministic: the same arguments give the same bytes.
"""

import json
import re
from importlib import metadata

from fxshade.sim.tools.benchrun import ICARUS_FLAGS, VERILATOR_BENCH_FLAGS

__all__ = ["MODEL_WAIVERS", "default_version", "core_file"]

#: Verilator options of the lint and sim targets of a unit with vendor primitives: Yosys writes
#: their instances with the used pins only, which the models, as the primitives, declare all.
MODEL_WAIVERS = ("-Wno-PINMISSING",)

_VERILOG = (".v", ".sv", ".vh", ".svh")
_NAME_PART = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")
_VERSION = re.compile(r"^[0-9]+(\.[0-9]+)*(-r[0-9]+)?$")


def default_version():
    """The version of the installed fxshade package, or ``"0"`` if it has no metadata."""
    try:
        return metadata.version("fxshade")
    except metadata.PackageNotFoundError:
        return "0"


def _quoted(text):
    # A JSON string is a YAML flow scalar: safe for any file name.
    return json.dumps(text)


def _files(names):
    return "\n".join(f"      - {_quoted(name)}" for name in names)


def core_file(sidecar, verilog_name, testbench_files=None, *, model_files=None,
              vendor="fxshade", library="fxshade", version=None):
    """The text of a FuseSoC CAPI2 core file for the unit of ``sidecar``.

    Parameters
    ----------
    sidecar : dict
        The unit's sidecar (its ``"top"`` is the core's name and the RTL's top level).
    verilog_name : str
        The unit's Verilog file, relative to the folder of the core file.
    testbench_files : mapping or iterable of str, optional
        The test bench's files (the keys of :func:`fxshade.sim.verify.testbench.testbench`'s
        result), relative to the folder of the core file: Verilog files (``.v``, ``.sv``) go
        to the ``tb`` fileset, the others to ``vectors``. Without them the core has no
        ``sim`` target.
    model_files : iterable of str, optional
        The behavioural models of the vendor primitives that the unit instantiates
        (:func:`fxshade.sim.verify.kit.model_files`), Verilog files relative to the folder of
        the core file: the ``models`` fileset of the lint and sim targets.
    vendor, library : str
        The first two fields of the core's VLNV name: letters, digits, ``_``, ``.``, ``-``.
    version : str, optional
        The last field, e.g. ``"1.2.0"`` (digits and dots, optionally ``-rN``); defaults to
        the version of fxshade (:func:`default_version`).

    Returns
    -------
    str
        The core file's text, starting with ``CAPI=2:``.

    Raises
    ------
    ValueError
        If the sidecar has no plain module name as ``"top"``, ``verilog_name`` is not a
        relative Verilog file name, a test bench or model file name is absolute or leaves the
        folder, a model file is not a Verilog file, no test bench file holds the module
        ``<top>_tb``, or ``vendor``, ``library`` or ``version`` is not of the allowed form.
    """
    top = sidecar.get("top") if isinstance(sidecar, dict) else None
    if not isinstance(top, str) or not top.isidentifier():
        raise ValueError(f"sidecar['top'] must be a Verilog module name, not {top!r}")
    version = default_version() if version is None else version
    for name, value, pattern in (("vendor", vendor, _NAME_PART), ("library", library, _NAME_PART),
                                 ("version", version, _VERSION)):
        if not isinstance(value, str) or not pattern.match(value):
            raise ValueError(f"{name} must match {pattern.pattern}, not {value!r}")
    _check_relative(verilog_name, "verilog_name")
    if not verilog_name.endswith(_VERILOG):
        raise ValueError(f"verilog_name must name a Verilog file ({', '.join(_VERILOG)}), not "
                         f"{verilog_name!r}")
    names = list(testbench_files or ())
    for name in names:
        _check_relative(name, "testbench_files")
    models = list(model_files or ())
    for name in models:
        _check_relative(name, "model_files")
        if not name.endswith(_VERILOG):
            raise ValueError(f"model_files must name Verilog files ({', '.join(_VERILOG)}), "
                             f"not {name!r}")
    bench = [name for name in names if name.endswith(_VERILOG)]
    data = [name for name in names if not name.endswith(_VERILOG)]
    if names and not any(name.rsplit("/", 1)[-1].startswith(f"{top}_tb.") for name in bench):
        raise ValueError(f"testbench_files must hold the bench {top}_tb.v, not {names}")

    lines = [
        "CAPI=2:",
        f"# Generated by fxshade: the unit {top}"
        + (", its self-checking test bench and golden vectors." if names else "."),
        f"name: {_quoted(f'{vendor}:{library}:{top}:{version}')}",
        f"description: {_quoted(f'{top}: a fixed-point shading unit generated by fxshade')}",
        "",
        "filesets:",
        "  rtl:",
        "    files:",
        _files([verilog_name]),
        "    file_type: verilogSource",
    ]
    if models:
        lines += ["  # Behavioural models of the vendor primitives: for lint and simulation only.",
                  "  models:", "    files:", _files(models), "    file_type: verilogSource"]
    if names:
        lines += ["  tb:", "    files:", _files(bench), "    file_type: verilogSource"]
        if data:
            lines += ["  vectors:", "    files:"]
            lines += [f"      - {_quoted(name)}: {{copyto: {_quoted(name.rsplit('/', 1)[-1])}}}"
                      for name in data]
            lines += ["    file_type: user"]
    waivers = list(MODEL_WAIVERS) if models else []
    lines += [
        "",
        "targets:",
        "  default:",
        "    filesets: [rtl]",
        f"    toplevel: {top}",
        "  lint:",
        "    default_tool: verilator",
        f"    filesets: [{', '.join(['rtl'] + (['models'] if models else []))}]",
        f"    toplevel: {top}",
        "    tools:",
        "      verilator:",
        "        mode: lint-only",
        f"        verilator_options: [{', '.join(['-Wall'] + waivers)}]",
    ]
    if names:
        filesets = ", ".join(["rtl"] + (["models"] if models else []) + ["tb"]
                             + (["vectors"] if data else []))
        # --main and --exe are what binary mode adds; the rest are the bench's own flags.
        verilator_options = [flag for flag in VERILATOR_BENCH_FLAGS
                             if flag not in ("--main", "--exe")] + waivers
        lines += [
            "  sim:",
            "    default_tool: icarus",
            f"    filesets: [{filesets}]",
            f"    toplevel: {top}_tb",
            "    tools:",
            "      icarus:",
            f"        iverilog_options: [{', '.join(map(_quoted, ICARUS_FLAGS))}]",
            "      verilator:",
            "        mode: binary",
            f"        verilator_options: [{', '.join(map(_quoted, verilator_options))}]",
        ]
    return "\n".join(lines) + "\n"


def _check_relative(name, argument):
    if not isinstance(name, str) or not name or name.startswith("/") \
            or ".." in name.split("/") or "\\" in name:
        raise ValueError(f"{argument} must hold file names relative to the core's folder "
                         f"(no absolute path, no '..'), not {name!r}")
