"""The same co-simulation in Icarus Verilog, when ``iverilog`` and ``vvp`` are on PATH.

A generated Verilog test bench reads the input vectors from hex files, drives the unit's
streams with optional random backpressure and input gaps, checks that a stalled output holds,
and writes the output codes, which are compared with the unit's model. Icarus is
an event-driven simulator, thousands of times slower than Verilator: it is a second opinion on
the Verilog for some thousands of vectors, not an exhaustive check. Vendor primitives are
compiled with their models (:func:`fxshade.sim.verify.cosim.simulation_models`).
"""

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from fxshade.hdl.units import unit_from_sidecar
from fxshade.sim.tools.benchrun import icarus_available
from fxshade.model.errors import FxshadeError, ToolError

from fxshade.sim.verify.vectors import hex_lines
from fxshade.sim.verify.cosim import (CosimReport, check_vectors, compare_chunk,
                                      expected_outputs, simulation_models)

__all__ = ["icarus_available", "testbench", "simulate_icarus", "cosim_icarus"]


def _threshold(probability, name):
    if isinstance(probability, bool) or not isinstance(probability, (int, float)) \
            or not 0 <= probability < 1:
        raise ValueError(f"{name} must be a probability in [0, 1), not {probability!r}")
    return round(probability * 65536)


def testbench(sidecar, count, *, backpressure=0.0, gaps=0.0, seed=1):
    """The Verilog test bench ``fxshade_tb`` for a unit described by ``sidecar``.

    It reads ``count`` vectors from ``cos.hex`` (and ``n.hex`` when the unit has an n port),
    writes ``count`` output codes to ``y.hex``, and prints ``protocol: ...`` and stops if a
    stalled output changes or the outputs do not all come out in time.
    """
    ports = sidecar["ports"]
    name = {role: port["name"] for role, port in ports.items()}
    width = {role: port["width"] for role, port in ports.items()}
    has_n = "in_n" in ports
    stall, gap = _threshold(backpressure, "backpressure"), _threshold(gaps, "gaps")
    limit = 1000 + 50 * (count + sidecar["latency_cycles"])
    n_decl = (f"  reg [{width['in_n'] - 1}:0] {name['in_n']} = 0;\n"
              f"  reg [{width['in_n'] - 1}:0] n_mem [0:{max(count, 1) - 1}];\n") if has_n else ""
    n_read = '    $readmemh("n.hex", n_mem);\n' if has_n else ""
    n_drive = f"      {name['in_n']} = n_mem[next];\n" if has_n else ""
    n_port = f",\n    .{name['in_n']}({name['in_n']})" if has_n else ""
    return f"""`timescale 1ns/1ps
module fxshade_tb;
  reg {name['clk']} = 0;
  reg {name['rst']} = 1;
  reg {name['in_valid']} = 0;
  reg {name['out_ready']} = 0;
  reg [{width['in_cos'] - 1}:0] {name['in_cos']} = 0;
{n_decl}  wire {name['in_ready']};
  wire {name['out_valid']};
  wire [{width['out_y'] - 1}:0] {name['out_y']};
  reg [{width['in_cos'] - 1}:0] cos_mem [0:{max(count, 1) - 1}];
  reg [{width['out_y'] - 1}:0] held_y;
  reg held = 0, pending = 0, running = 0;
  integer next = 0, got = 0, cycle = 0, fd, seed = {int(seed)};

  {sidecar['top']} dut (
    .{name['clk']}({name['clk']}),
    .{name['rst']}({name['rst']}),
    .{name['in_valid']}({name['in_valid']}),
    .{name['in_ready']}({name['in_ready']}),
    .{name['in_cos']}({name['in_cos']}){n_port},
    .{name['out_valid']}({name['out_valid']}),
    .{name['out_ready']}({name['out_ready']}),
    .{name['out_y']}({name['out_y']}));

  always #5 {name['clk']} = ~{name['clk']};

  initial begin
    $readmemh("cos.hex", cos_mem);
{n_read}    fd = $fopen("y.hex", "w");
    if ({count} == 0) begin $fclose(fd); $finish; end
    repeat (2) @(posedge {name['clk']});
    running = 1;
  end

  // Inputs change after the falling edge; transfers are sampled before the rising edge.
  always @(negedge {name['clk']}) if (running) begin
    {name['rst']} = 0;
    if (!pending && next < {count} && ($random(seed) & 32'hffff) >= {gap}) begin
      {name['in_cos']} = cos_mem[next];
{n_drive}      pending = 1;
    end
    {name['in_valid']} = pending;
    {name['out_ready']} = ($random(seed) & 32'hffff) >= {stall};
    #2;
    if (held && (!{name['out_valid']} || {name['out_y']} !== held_y)) begin
      $display("protocol: out_valid or out_y changed while out_ready was low, at cycle %0d",
               cycle);
      $finish;
    end
    held = {name['out_valid']} && !{name['out_ready']};
    held_y = {name['out_y']};
    if ({name['out_valid']} && {name['out_ready']}) begin
      $fwrite(fd, "%h\\n", {name['out_y']});
      got = got + 1;
    end
    if ({name['in_valid']} && {name['in_ready']}) begin
      next = next + 1;
      pending = 0;
    end
    cycle = cycle + 1;
    if (got == {count}) begin
      $fclose(fd);
      $display("stats cycles=%0d vectors=%0d", cycle, got);
      $finish;
    end
    if (cycle > {limit}) begin
      $display("protocol: %0d of {count} samples never came out", {count} - got);
      $fclose(fd);
      $finish;
    end
  end
endmodule
"""


def simulate_icarus(verilog_text, sidecar, cos_codes, n_codes=None, *, backpressure=0.0,
                    gaps=0.0, seed=1):
    """Run the unit in Icarus Verilog on input vectors; return ``(outputs, report)`` as
    :func:`fxshade.sim.verify.cosim.simulate` does (``report.build`` is None).

    Raises
    ------
    fxshade.model.errors.ToolError
        If Icarus is not on PATH, or fails to compile or run the design.
    """
    if not icarus_available():
        raise ToolError("iverilog", "Icarus Verilog (iverilog and vvp) is not on PATH")
    cos, n = check_vectors(unit_from_sidecar(sidecar), cos_codes, n_codes)
    report = CosimReport(expected_vectors=len(cos))
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fxshade-icarus-") as tmp:
        folder = Path(tmp)
        (folder / "design.v").write_text(verilog_text, encoding="utf-8")
        models = []
        for path in simulation_models(verilog_text):
            shutil.copyfile(path, folder / path.name)
            models.append(path.name)
        (folder / "tb.v").write_text(testbench(sidecar, len(cos), backpressure=backpressure,
                                               gaps=gaps, seed=seed))
        (folder / "cos.hex").write_text(hex_lines(cos, sidecar["ports"]["in_cos"]["width"]))
        if "in_n" in sidecar["ports"]:
            (folder / "n.hex").write_text(hex_lines(n, sidecar["ports"]["in_n"]["width"]))
        for command in (["iverilog", "-g2012", "-s", "fxshade_tb", "-o", "sim.vvp", "tb.v",
                         "design.v", *models], ["vvp", "-n", "sim.vvp"]):
            result = subprocess.run(command, cwd=folder, capture_output=True, text=True,
                                    check=False)
            if result.returncode != 0:
                raise ToolError(command[0], f"failed with status {result.returncode}:\n"
                                f"{result.stdout}{result.stderr}")
        for line in result.stdout.splitlines():
            if line.startswith("protocol: "):
                report.protocol_error = line[len("protocol: "):]
            elif line.startswith("stats "):
                report.cycles = int(line.split()[1].split("=")[1])
        text = (folder / "y.hex").read_text().split()
    try:
        outputs = np.array([int(word, 16) for word in text], dtype=np.int64)
    except ValueError:
        raise FxshadeError(f"Icarus wrote an undefined output (x or z) among {text[:10]}") \
            from None
    report.vectors = len(outputs)
    report.seconds = time.perf_counter() - start
    return outputs, report


def cosim_icarus(unit, cos_codes, n_codes=None, *, backpressure=0.0, gaps=0.0, seed=1,
                 model_config=None, max_report=10):
    """Compare the outputs of the emitted Verilog, run in Icarus, with the model.

    Parameters are those of :func:`fxshade.sim.verify.cosim.cosim_vectors`.

    Returns
    -------
    CosimReport
    """
    from fxshade.hdl.export import as_unit, verilog
    unit = as_unit(unit)
    text, sidecar = verilog(unit)
    model_unit = unit if model_config is None else as_unit(model_config)
    cos, n = check_vectors(unit, cos_codes, n_codes)
    outputs, report = simulate_icarus(text, sidecar, cos, n, backpressure=backpressure,
                                      gaps=gaps, seed=seed)
    checked = len(outputs)
    report.vectors = 0
    expected = expected_outputs(model_unit, cos[:checked], None if n is None else n[:checked])

    def inputs_at(i):
        return int(cos[i]), getattr(unit, "n_const", None) if n is None else int(n[i])

    compare_chunk(report, outputs, expected, inputs_at, max_report)
    return report
