// Behavioural simulation model of Lattice ECP5's LUT4 (Yosys's share/ecp5/cells_sim.v), for
// co-simulating the Verilog that fxshade.hdl.export emits with pipeline.multiplier = "ecp5":
// Z is bit {D, C, B, A} of INIT.

module LUT4 (A, B, C, D, Z);
  parameter [15:0] INIT = 16'h0000;
  input A, B, C, D;
  output Z;
  assign Z = INIT[{D, C, B, A}];
endmodule
