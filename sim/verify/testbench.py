"""A self-checking Verilog test bench for an emitted unit, with its golden vectors.

:func:`testbench` writes a plain Verilog-2005 bench, ``<top>_tb``, and ``$readmemh`` files of
the input and expected output codes, for users who want to check the IP in their own flow
without Python. The bench reads nothing but the sidecar's port list, so that it serves any
unit: its input data ports are the roles ``in_*`` other than ``in_valid``/``in_ready``, its
output data ports the roles ``out_*`` other than ``out_valid``/``out_ready``.

The bench holds reset (``rst``, synchronous, active high) for three rising edges, then drives
the input stream with pseudo-random gaps and the output stream with pseudo-random backpressure
from a 32-bit xorshift generator of a fixed seed, so that a run is the same in every simulator.
All of its signals change by non-blocking assignment on the rising edge, so it has no race with
the unit. It checks that an output held by backpressure keeps its valid and its payload, that
every output comes out equal to the expected one and in order, and that outputs keep coming
(a timeout). At the end it prints exactly one line, ``PASS: N vectors`` or
``FAIL: M of N mismatched`` (after up to :data:`MAX_REPORTED` lines on the first faults), and
calls ``$finish``. A vector counts as mismatched if it came out wrong, if the output changed
while it was held, or if it never came out.

It runs in Icarus Verilog (``iverilog -g2005``) and in Verilator (``verilator --binary
--timing``); the ``$readmemh`` paths are relative, so the simulator runs in the folder of the
hex files. A unit that instantiates vendor primitives is compiled with their behavioural models
(``MULT18X18D.v``, see :mod:`fxshade.sim.verify.kit`), and in Verilator with
``-Wno-PINMISSING``: its instances leave the primitives' unused pins open.
"""

import numpy as np

from fxshade.sim.verify.vectors import hex_lines

__all__ = ["MAX_REPORTED", "data_ports", "testbench"]

#: How many faults (mismatches, stall violations) the bench prints before its result line.
MAX_REPORTED = 10

_HANDSHAKE = frozenset({"in_valid", "in_ready", "out_valid", "out_ready"})
_CONTROL = ("clk", "rst", "in_valid", "in_ready", "out_valid", "out_ready")


def data_ports(sidecar):
    """The data ports of the unit that ``sidecar`` describes.

    Returns
    -------
    (dict, dict)
        ``{field: port}`` for the inputs and for the outputs, in the sidecar's order; a field
        is the role without its ``in_``/``out_`` prefix, a port the sidecar's
        ``{"name": ..., "width": ...}``.

    Raises
    ------
    ValueError
        If the sidecar lacks a control port (clk, rst and the four handshake roles), has no
        input or no output data port, has a port width that is not an int >= 1, or has an
        input and an output field of the same name (their hex files would collide).
    """
    ports = sidecar.get("ports") if isinstance(sidecar, dict) else None
    if not isinstance(ports, dict):
        raise ValueError("sidecar must be a dict with a 'ports' dict, as "
                         "fxshade.hdl.export.verilog returns")
    missing = [role for role in _CONTROL if role not in ports]
    if missing:
        raise ValueError(f"sidecar['ports'] lacks the control roles {missing}")
    for role, port in ports.items():
        width = port.get("width") if isinstance(port, dict) else None
        if isinstance(width, bool) or not isinstance(width, int) or width < 1 \
                or not isinstance(port.get("name"), str) or not port["name"]:
            raise ValueError(f"sidecar['ports'][{role!r}] must have a 'name' and an int "
                             f"'width' >= 1, not {port!r}")
    inputs = {role[3:]: port for role, port in ports.items()
              if role.startswith("in_") and role not in _HANDSHAKE}
    outputs = {role[4:]: port for role, port in ports.items()
               if role.startswith("out_") and role not in _HANDSHAKE}
    if not inputs or not outputs:
        raise ValueError(f"sidecar['ports'] must have in_* and out_* data roles besides the "
                         f"handshakes, not {list(ports)}")
    both = sorted(set(inputs) & set(outputs))
    if both:
        raise ValueError(f"sidecar['ports'] has input and output fields of the same names "
                         f"{both}: their golden files would collide")
    return inputs, outputs


def _probability(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 1:
        raise ValueError(f"{name} must be a probability in [0, 1), not {value!r}")
    return round(value * 65536)


def _codes(vectors, fields, name):
    """``vectors`` as int64 arrays, one per field, checked against the port widths."""
    if not isinstance(vectors, dict):
        raise ValueError(f"{name} must be a dict of field -> codes, not {type(vectors).__name__}")
    if set(vectors) != set(fields):
        raise ValueError(f"{name} must have the fields {sorted(fields)}, not "
                         f"{sorted(map(str, vectors))}")
    arrays = {}
    for field, port in fields.items():
        codes = np.asarray(vectors[field])
        if codes.ndim != 1 or (codes.size and not np.issubdtype(codes.dtype, np.integer)):
            raise ValueError(f"{name}[{field!r}] must be a 1-D array of integer codes")
        codes = codes.astype(np.int64)
        width = port["width"]
        # Either reading of the word: signed from -2**(w-1), unsigned up to 2**w - 1.
        low, high = -(1 << (width - 1)), (1 << width) - 1
        if codes.size and (codes.min() < low or codes.max() > high):
            raise ValueError(f"{name}[{field!r}] has codes outside [{low}, {high}], the range "
                             f"of its {width}-bit port {port['name']!r}")
        arrays[field] = codes
    return arrays


def _seed_state(seed):
    """A non-zero xorshift32 state from ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 1 << 32:
        raise ValueError(f"seed must be an int in [0, 2**32), not {seed!r}")
    state = (seed * 0x9E3779B1 + 0x6A09E667) & 0xFFFFFFFF
    return state or 1


def _vector(width):
    return f"[{width - 1}:0] " if width > 1 else ""


def testbench(sidecar, inputs, expected, *, backpressure=0.3, gaps=0.2, seed=1, models=()):
    """A self-checking Verilog test bench and its golden files for the unit of ``sidecar``.

    Parameters
    ----------
    sidecar : dict
        The unit's sidecar, as :func:`fxshade.hdl.export.verilog` returns it; only ``"top"``,
        ``"ports"`` and ``"latency_cycles"`` are read.
    inputs, expected : dict of str to array_like of int
        The input codes and the expected output codes, by field (the role without its
        ``in_``/``out_`` prefix, e.g. ``{"cos": ..., "n": ...}`` and ``{"y": ...}``), every
        array of the same length N >= 1. A code may be given in the signed or the unsigned
        reading of its port's word; the files hold two's complement.
    backpressure : float
        Probability in [0, 1) that the bench holds ``out_ready`` low in a cycle.
    gaps : float
        Probability in [0, 1) that the bench leaves ``in_valid`` low in a cycle when it could
        offer the next input.
    seed : int
        Seed in [0, 2**32) of the bench's pseudo-random generator.
    models : sequence of str
        File names of the behavioural models of vendor primitives that the unit instantiates
        (:func:`fxshade.sim.verify.kit.model_files`); the bench's header names them among the
        files to compile. They change nothing else.

    Returns
    -------
    dict of str to str
        ``{filename: text}``: ``<top>_tb.v``, then ``<top>_<field>.hex`` for each input and
        each output field, one word a line in hex digits of the port's width. The same
        arguments give the same bytes.

    Raises
    ------
    ValueError
        If the sidecar does not describe a streaming unit (see :func:`data_ports`), the fields
        of ``inputs`` or ``expected`` are not those of its ports, the arrays differ in length
        or are empty, a code does not fit its port, ``backpressure``, ``gaps`` or ``seed``
        is out of range, or ``models`` is not a sequence of Verilog file names.
    """
    in_ports, out_ports = data_ports(sidecar)
    top = sidecar.get("top")
    if not isinstance(top, str) or not top.isidentifier():
        raise ValueError(f"sidecar['top'] must be a Verilog module name, not {top!r}")
    latency = sidecar.get("latency_cycles", 0)
    if isinstance(latency, bool) or not isinstance(latency, int) or latency < 0:
        raise ValueError(f"sidecar['latency_cycles'] must be an int >= 0, not {latency!r}")
    in_codes = _codes(inputs, in_ports, "inputs")
    out_codes = _codes(expected, out_ports, "expected")
    lengths = {len(codes) for codes in (*in_codes.values(), *out_codes.values())}
    if len(lengths) != 1 or 0 in lengths:
        raise ValueError(f"inputs and expected must hold the same number N >= 1 of codes per "
                         f"field, not {sorted(lengths)}")
    count = lengths.pop()
    stall = _probability(backpressure, "backpressure")
    gap = _probability(gaps, "gaps")
    state = _seed_state(seed)
    if isinstance(models, str) or not all(isinstance(name, str) and name.endswith(".v")
                                          and "\n" not in name for name in models):
        raise ValueError(f"models must be a sequence of Verilog file names (*.v), not "
                         f"{models!r}")
    # Cycles without an output transfer before the bench gives up: the latency plus fifty times
    # the mean wait for one cycle with both an input offered and the output ready.
    limit = 100 + latency + int(50 / ((1 - stall / 65536) * (1 - gap / 65536)))

    files = {f"{top}_tb.v": _bench_text(sidecar, top, in_ports, out_ports, count, latency,
                                        stall, gap, state, limit, list(models))}
    for field, port in in_ports.items():
        files[f"{top}_{field}.hex"] = hex_lines(in_codes[field], port["width"])
    for field, port in out_ports.items():
        files[f"{top}_{field}.hex"] = hex_lines(out_codes[field], port["width"])
    return files


def _bench_text(sidecar, top, in_ports, out_ports, count, latency, stall, gap, state, limit,
                models):
    name = {role: port["name"] for role, port in sidecar["ports"].items()}
    clk, rst = name["clk"], name["rst"]
    in_valid, in_ready = name["in_valid"], name["in_ready"]
    out_valid, out_ready = name["out_valid"], name["out_ready"]
    index = max(1, (count - 1).bit_length())
    last = count - 1

    declarations, memories, reads, connections = [], [], [], []
    for field, port in in_ports.items():
        width = _vector(port["width"])
        declarations.append(f"  reg {width}{port['name']} = 0;")
        memories.append(f"  reg {width}tb_in_{field} [0:{last}];")
        reads.append(f'    $readmemh("{top}_{field}.hex", tb_in_{field});')
    for field, port in out_ports.items():
        width = _vector(port["width"])
        declarations.append(f"  wire {width}{port['name']};")
        memories.append(f"  reg {width}tb_expect_{field} [0:{last}];")
        memories.append(f"  reg {width}tb_held_{field} = 0;")
        reads.append(f'    $readmemh("{top}_{field}.hex", tb_expect_{field});')
    for role, port in sidecar["ports"].items():
        connections.append(f"    .{port['name']}({port['name']})")

    load = "\n".join(f"          {port['name']} <= tb_in_{field}[tb_next[{index - 1}:0]];"
                     for field, port in in_ports.items())
    held_changed = " || ".join(f"{port['name']} !== tb_held_{field}"
                               for field, port in out_ports.items())
    hold = "\n".join(f"      tb_held_{field} <= {port['name']};"
                     for field, port in out_ports.items())
    wrong = " || ".join(f"{port['name']} !== tb_expect_{field}[tb_got[{index - 1}:0]]"
                        for field, port in out_ports.items())
    shown_inputs = " ".join(f"{field}=%h" for field in in_ports)
    input_values = ", ".join(f"tb_in_{field}[tb_got[{index - 1}:0]]" for field in in_ports)
    shown_outputs = ", ".join(f"{field}=%h expected %h" for field in out_ports)
    output_values = ", ".join(f"{port['name']}, tb_expect_{field}[tb_got[{index - 1}:0]]"
                              for field, port in out_ports.items())
    compile_note = ""
    if models:
        compile_note = (f"// Compile it with the unit's Verilog and {', '.join(models)}, "
                        f"behavioural models of the\n// vendor primitives that the unit "
                        f"instantiates (in Verilator with -Wno-PINMISSING).\n")
    shown_held = ", ".join(f"{field} %h -> %h" for field in out_ports)
    held_values = ", ".join(f"tb_held_{field}, {port['name']}"
                            for field, port in out_ports.items())
    return f"""\
// Generated by fxshade: a self-checking test bench for {top}, {count} vectors.
// Run it where its hex files are; it prints "PASS: {count} vectors" or "FAIL: M of {count} \
mismatched".
{compile_note}\
// No timescale directive: the unit has none and Verilator refuses a mix; delays are in
// default units.
module {top}_tb;
  localparam integer N = {count};
  // A timeout after LIMIT cycles without an output; out_ready is low in a cycle whose draw
  // (16 bits of a xorshift32) is below STALL, in_valid withheld where another is below GAP.
  localparam integer LIMIT = {limit};
  localparam [15:0] STALL = 16'd{stall};
  localparam [15:0] GAP = 16'd{gap};
  localparam integer SHOWN = {MAX_REPORTED};

  reg {clk} = 1'b0;
  reg {rst} = 1'b1;
  reg {in_valid} = 1'b0;
  reg {out_ready} = 1'b0;
  wire {in_ready};
  wire {out_valid};
{chr(10).join(declarations)}
{chr(10).join(memories)}
  reg [31:0] tb_random = 32'h{state:08x};
  reg [1:0] tb_reset_edges = 2'd0;
  reg tb_held = 1'b0;      // the output was valid and not ready at the last edge
  reg tb_hold_bad = 1'b0;  // it changed while held: the vector it carries is wrong
  reg tb_done = 1'b0;      // the result line is out
  integer tb_next = 0;     // inputs transferred
  integer tb_got = 0;      // outputs transferred
  integer tb_bad = 0;      // vectors mismatched
  integer tb_shown = 0;    // faults printed
  integer tb_idle = 0;     // cycles since the last output transfer

  {top} dut (
{(","+chr(10)).join(connections)});

  always #5 {clk} = ~{clk};

  function [31:0] xorshift32;
    input [31:0] x;
    reg [31:0] a;
    begin
      a = x ^ (x << 13);
      a = a ^ (a >> 17);
      xorshift32 = a ^ (a << 5);
    end
  endfunction

  initial begin
{chr(10).join(reads)}
  end

  // Prints the one result line, once, and stops.
  task tb_finish;
    begin
      if (!tb_done) begin
        tb_done = 1'b1;
        if (tb_bad == 0)
          $display("PASS: %0d vectors", N);
        else
          $display("FAIL: %0d of %0d mismatched", tb_bad, N);
        $finish;
      end
    end
  endtask

  always @(posedge {clk}) begin
    tb_random <= xorshift32(tb_random);
    if (tb_done) begin
      // Nothing after the result line.
    end else if ({rst}) begin
      tb_reset_edges <= tb_reset_edges + 2'd1;
      if (tb_reset_edges == 2'd2) {rst} <= 1'b0;
    end else begin
      // The output stream: a held output keeps valid and payload; transfers in order.
      if (tb_held && ({out_valid} !== 1'b1 || {held_changed})) begin
        if (tb_shown < SHOWN)
          $display("stall: output %0d changed while out_ready was low: valid %b, {shown_held}",
                   tb_got, {out_valid}, {held_values});
        tb_shown = tb_shown + 1;
        tb_hold_bad = 1'b1;
      end
      if ({out_valid} !== 1'b0 && {out_valid} !== 1'b1) begin
        $display("undefined: out_valid is %b after %0d outputs", {out_valid}, tb_got);
        tb_bad = tb_bad + (N - tb_got);
        tb_finish;
      end
      if ({out_valid} && {out_ready}) begin
        if (tb_hold_bad || {wrong}) begin
          if (tb_shown < SHOWN)
            $display("mismatch: vector %0d ({shown_inputs}): {shown_outputs}", tb_got,
                     {input_values},
                     {output_values});
          tb_shown = tb_shown + 1;
          tb_bad = tb_bad + 1;
        end
        tb_hold_bad = 1'b0;
        tb_got = tb_got + 1;
        tb_idle = 0;
      end else begin
        tb_idle = tb_idle + 1;
      end
      tb_held <= {out_valid} && !{out_ready};
{hold}
      {out_ready} <= tb_random[31:16] >= STALL;
      // The input stream: valid and payload hold until the transfer.
      if ({in_valid} && {in_ready}) tb_next = tb_next + 1;
      if (!{in_valid} || {in_ready}) begin
        if (tb_next < N && tb_random[15:0] >= GAP) begin
          {in_valid} <= 1'b1;
{load}
        end else begin
          {in_valid} <= 1'b0;
        end
      end
      if (tb_got == N) tb_finish;
      if (tb_idle > LIMIT) begin
        $display("timeout: no output for %0d cycles; %0d of %0d came out", LIMIT, tb_got, N);
        tb_bad = tb_bad + (N - tb_got);
        tb_finish;
      end
    end
  end
endmodule
"""
