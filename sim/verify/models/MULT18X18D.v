// Behavioural simulation model of Lattice ECP5's MULT18X18D (sysDSP 18x18 multiplier), for
// co-simulating the Verilog that fxshade.hdl.export emits with pipeline.multiplier = "ecp5".
//
// Ports and parameters are those of the primitive (Yosys's share/ecp5/cells_bb.v), so that the
// instances of fxshade.hdl.dsp.Multiplier elaborate unchanged. Modelled:
//   * the A, B and C input registers, the pipeline register and the output register, each
//     bypassed when its REG_*_CLK is "NONE", else clocked by the named CLK0..CLK3 on its
//     rising edge, enabled by the named CE0..CE3 and cleared by the named RST0..RST3
//     (active high; synchronous with RESETMODE = "SYNC", asynchronous with "ASYNC"; the
//     reset takes precedence over the enable); every register starts at 0, as after
//     configuration;
//   * P[35:0] = A * B, the 36 low bits of the product, with A signed when SIGNEDA is high and
//     B signed when SIGNEDB is high (both sampled with their operand by the input register);
//     SIGNEDP = SIGNEDA | SIGNEDB, through the pipeline and output registers with P;
//   * SOURCEA and SOURCEB select the shift inputs SRIA and SRIB (SOURCEB_MODE = "B_SHIFT");
//     ROA, ROB, ROC, SROA and SROB are the outputs of the input registers.
// Not modelled (elaboration fails on a missing module named after the mode): HIGHSPEED_CLK
// other than "NONE", MULT_BYPASS = "ENABLED", SOURCEB_MODE other than "B_SHIFT", CAS_MATCH_REG
// = "TRUE", and unknown clock, enable or reset names. GSR, the global set/reset, has no
// signal here and CLKn_DIV no effect. fxshade's instances use unsigned operands, the four
// registers on CLK0 and CE0, and tie every reset low.

module MULT18X18D (
  A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0, B17, B16, B15,
  B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0, C17, C16, C15, C14, C13, C12,
  C11, C10, C9, C8, C7, C6, C5, C4, C3, C2, C1, C0, SIGNEDA, SIGNEDB, SOURCEA, SOURCEB, CLK3, CLK2,
  CLK1, CLK0, CE3, CE2, CE1, CE0, RST3, RST2, RST1, RST0, SRIA17, SRIA16, SRIA15, SRIA14, SRIA13,
  SRIA12, SRIA11, SRIA10, SRIA9, SRIA8, SRIA7, SRIA6, SRIA5, SRIA4, SRIA3, SRIA2, SRIA1, SRIA0,
  SRIB17, SRIB16, SRIB15, SRIB14, SRIB13, SRIB12, SRIB11, SRIB10, SRIB9, SRIB8, SRIB7, SRIB6, SRIB5,
  SRIB4, SRIB3, SRIB2, SRIB1, SRIB0, SROA17, SROA16, SROA15, SROA14, SROA13, SROA12, SROA11, SROA10,
  SROA9, SROA8, SROA7, SROA6, SROA5, SROA4, SROA3, SROA2, SROA1, SROA0, SROB17, SROB16, SROB15,
  SROB14, SROB13, SROB12, SROB11, SROB10, SROB9, SROB8, SROB7, SROB6, SROB5, SROB4, SROB3, SROB2,
  SROB1, SROB0, ROA17, ROA16, ROA15, ROA14, ROA13, ROA12, ROA11, ROA10, ROA9, ROA8, ROA7, ROA6,
  ROA5, ROA4, ROA3, ROA2, ROA1, ROA0, ROB17, ROB16, ROB15, ROB14, ROB13, ROB12, ROB11, ROB10, ROB9,
  ROB8, ROB7, ROB6, ROB5, ROB4, ROB3, ROB2, ROB1, ROB0, ROC17, ROC16, ROC15, ROC14, ROC13, ROC12,
  ROC11, ROC10, ROC9, ROC8, ROC7, ROC6, ROC5, ROC4, ROC3, ROC2, ROC1, ROC0, P35, P34, P33, P32, P31,
  P30, P29, P28, P27, P26, P25, P24, P23, P22, P21, P20, P19, P18, P17, P16, P15, P14, P13, P12,
  P11, P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0, SIGNEDP);
  parameter REG_INPUTA_CLK = "NONE";
  parameter REG_INPUTA_CE = "CE0";
  parameter REG_INPUTA_RST = "RST0";
  parameter REG_INPUTB_CLK = "NONE";
  parameter REG_INPUTB_CE = "CE0";
  parameter REG_INPUTB_RST = "RST0";
  parameter REG_INPUTC_CLK = "NONE";
  parameter REG_INPUTC_CE = "CE0";
  parameter REG_INPUTC_RST = "RST0";
  parameter REG_PIPELINE_CLK = "NONE";
  parameter REG_PIPELINE_CE = "CE0";
  parameter REG_PIPELINE_RST = "RST0";
  parameter REG_OUTPUT_CLK = "NONE";
  parameter REG_OUTPUT_CE = "CE0";
  parameter REG_OUTPUT_RST = "RST0";
  // Accepted and without effect here.
  /* verilator lint_off UNUSEDPARAM */
  parameter CLK0_DIV = "ENABLED";
  parameter CLK1_DIV = "ENABLED";
  parameter CLK2_DIV = "ENABLED";
  parameter CLK3_DIV = "ENABLED";
  parameter HIGHSPEED_CLK = "NONE";
  parameter GSR = "ENABLED";
  /* verilator lint_on UNUSEDPARAM */
  parameter CAS_MATCH_REG = "FALSE";
  parameter SOURCEB_MODE = "B_SHIFT";
  parameter MULT_BYPASS = "DISABLED";
  parameter RESETMODE = "SYNC";
  input A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0;
  input B17, B16, B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0;
  input C17, C16, C15, C14, C13, C12, C11, C10, C9, C8, C7, C6, C5, C4, C3, C2, C1, C0;
  input SIGNEDA, SIGNEDB, SOURCEA, SOURCEB, CLK3, CLK2, CLK1, CLK0, CE3, CE2, CE1, CE0, RST3, RST2,
        RST1, RST0;
  input SRIA17, SRIA16, SRIA15, SRIA14, SRIA13, SRIA12, SRIA11, SRIA10, SRIA9, SRIA8, SRIA7, SRIA6,
        SRIA5, SRIA4, SRIA3, SRIA2, SRIA1, SRIA0;
  input SRIB17, SRIB16, SRIB15, SRIB14, SRIB13, SRIB12, SRIB11, SRIB10, SRIB9, SRIB8, SRIB7, SRIB6,
        SRIB5, SRIB4, SRIB3, SRIB2, SRIB1, SRIB0;
  output SROA17, SROA16, SROA15, SROA14, SROA13, SROA12, SROA11, SROA10, SROA9, SROA8, SROA7, SROA6,
         SROA5, SROA4, SROA3, SROA2, SROA1, SROA0;
  output SROB17, SROB16, SROB15, SROB14, SROB13, SROB12, SROB11, SROB10, SROB9, SROB8, SROB7, SROB6,
         SROB5, SROB4, SROB3, SROB2, SROB1, SROB0;
  output ROA17, ROA16, ROA15, ROA14, ROA13, ROA12, ROA11, ROA10, ROA9, ROA8, ROA7, ROA6, ROA5, ROA4,
         ROA3, ROA2, ROA1, ROA0;
  output ROB17, ROB16, ROB15, ROB14, ROB13, ROB12, ROB11, ROB10, ROB9, ROB8, ROB7, ROB6, ROB5, ROB4,
         ROB3, ROB2, ROB1, ROB0;
  output ROC17, ROC16, ROC15, ROC14, ROC13, ROC12, ROC11, ROC10, ROC9, ROC8, ROC7, ROC6, ROC5, ROC4,
         ROC3, ROC2, ROC1, ROC0;
  output P35, P34, P33, P32, P31, P30, P29, P28, P27, P26, P25, P24, P23, P22, P21, P20, P19, P18,
         P17, P16, P15, P14, P13, P12, P11, P10, P9, P8, P7, P6, P5, P4, P3, P2, P1, P0;
  output SIGNEDP;

  // Unsupported modes fail at elaboration, in every simulator, on a module that does not
  // exist.
  generate
    if (HIGHSPEED_CLK != "NONE") begin : unsupported_highspeed_clk
      MULT18X18D_model_does_not_support_HIGHSPEED_CLK unsupported ();
    end
    if (MULT_BYPASS != "DISABLED") begin : unsupported_mult_bypass
      MULT18X18D_model_does_not_support_MULT_BYPASS unsupported ();
    end
    if (SOURCEB_MODE != "B_SHIFT") begin : unsupported_sourceb_mode
      MULT18X18D_model_does_not_support_SOURCEB_MODE unsupported ();
    end
    if (CAS_MATCH_REG != "FALSE") begin : unsupported_cas_match_reg
      MULT18X18D_model_does_not_support_CAS_MATCH_REG unsupported ();
    end
  endgenerate

  wire [17:0] a = SOURCEA
    ? {SRIA17, SRIA16, SRIA15, SRIA14, SRIA13, SRIA12, SRIA11, SRIA10, SRIA9,
       SRIA8, SRIA7, SRIA6, SRIA5, SRIA4, SRIA3, SRIA2, SRIA1, SRIA0}
    : {A17, A16, A15, A14, A13, A12, A11, A10, A9, A8, A7, A6, A5, A4, A3, A2, A1, A0};
  wire [17:0] b = SOURCEB
    ? {SRIB17, SRIB16, SRIB15, SRIB14, SRIB13, SRIB12, SRIB11, SRIB10, SRIB9,
       SRIB8, SRIB7, SRIB6, SRIB5, SRIB4, SRIB3, SRIB2, SRIB1, SRIB0}
    : {B17, B16, B15, B14, B13, B12, B11, B10, B9, B8, B7, B6, B5, B4, B3, B2, B1, B0};
  wire [17:0] c = {C17, C16, C15, C14, C13, C12, C11, C10, C9, C8, C7, C6, C5, C4, C3, C2, C1, C0};
  wire [3:0] clk = {CLK3, CLK2, CLK1, CLK0};
  wire [3:0] ce = {CE3, CE2, CE1, CE0};
  wire [3:0] rst = {RST3, RST2, RST1, RST0};

  // Input registers: each operand with its sign flag.
  wire [18:0] a_reg, b_reg;
  wire [17:0] c_reg;
  MULT18X18D__fxshade_register #(.WIDTH(19), .CLK(REG_INPUTA_CLK), .CE(REG_INPUTA_CE),
                                 .RST(REG_INPUTA_RST), .RESETMODE(RESETMODE))
    input_a (.clk(clk), .ce(ce), .rst(rst), .d({SIGNEDA, a}), .q(a_reg));
  MULT18X18D__fxshade_register #(.WIDTH(19), .CLK(REG_INPUTB_CLK), .CE(REG_INPUTB_CE),
                                 .RST(REG_INPUTB_RST), .RESETMODE(RESETMODE))
    input_b (.clk(clk), .ce(ce), .rst(rst), .d({SIGNEDB, b}), .q(b_reg));
  MULT18X18D__fxshade_register #(.WIDTH(18), .CLK(REG_INPUTC_CLK), .CE(REG_INPUTC_CE),
                                 .RST(REG_INPUTC_RST), .RESETMODE(RESETMODE))
    input_c (.clk(clk), .ce(ce), .rst(rst), .d(c), .q(c_reg));

  // The product of the operands, each sign-extended when its flag is set: 36 bits hold it.
  wire signed [18:0] a_ext = {a_reg[18] & a_reg[17], a_reg[17:0]};
  wire signed [18:0] b_ext = {b_reg[18] & b_reg[17], b_reg[17:0]};
  /* verilator lint_off UNUSEDSIGNAL */
  wire signed [37:0] product = a_ext * b_ext;
  /* verilator lint_on UNUSEDSIGNAL */

  // Pipeline and output registers: the product with its sign flag.
  wire [36:0] pipe_reg, out_reg;
  MULT18X18D__fxshade_register #(.WIDTH(37), .CLK(REG_PIPELINE_CLK), .CE(REG_PIPELINE_CE),
                                 .RST(REG_PIPELINE_RST), .RESETMODE(RESETMODE))
    pipeline (.clk(clk), .ce(ce), .rst(rst), .d({a_reg[18] | b_reg[18], product[35:0]}),
              .q(pipe_reg));
  MULT18X18D__fxshade_register #(.WIDTH(37), .CLK(REG_OUTPUT_CLK), .CE(REG_OUTPUT_CE),
                                 .RST(REG_OUTPUT_RST), .RESETMODE(RESETMODE))
    out_register (.clk(clk), .ce(ce), .rst(rst), .d(pipe_reg), .q(out_reg));

  assign {SIGNEDP, P35, P34, P33, P32, P31, P30, P29, P28, P27, P26, P25, P24, P23,
          P22, P21, P20, P19, P18, P17, P16, P15, P14, P13, P12, P11, P10,
          P9, P8, P7, P6, P5, P4, P3, P2, P1, P0} = out_reg;
  assign {ROA17, ROA16, ROA15, ROA14, ROA13, ROA12, ROA11, ROA10, ROA9,
          ROA8, ROA7, ROA6, ROA5, ROA4, ROA3, ROA2, ROA1, ROA0} = a_reg[17:0];
  assign {ROB17, ROB16, ROB15, ROB14, ROB13, ROB12, ROB11, ROB10, ROB9,
          ROB8, ROB7, ROB6, ROB5, ROB4, ROB3, ROB2, ROB1, ROB0} = b_reg[17:0];
  assign {ROC17, ROC16, ROC15, ROC14, ROC13, ROC12, ROC11, ROC10, ROC9,
          ROC8, ROC7, ROC6, ROC5, ROC4, ROC3, ROC2, ROC1, ROC0} = c_reg;
  assign {SROA17, SROA16, SROA15, SROA14, SROA13, SROA12, SROA11, SROA10, SROA9,
          SROA8, SROA7, SROA6, SROA5, SROA4, SROA3, SROA2, SROA1, SROA0} = a_reg[17:0];
  assign {SROB17, SROB16, SROB15, SROB14, SROB13, SROB12, SROB11, SROB10, SROB9,
          SROB8, SROB7, SROB6, SROB5, SROB4, SROB3, SROB2, SROB1, SROB0} = b_reg[17:0];
endmodule

/* verilator lint_off DECLFILENAME */
// One register of MULT18X18D: bypassed when CLK is "NONE", else clocked by clk[CLK],
// enabled by ce[CE] and cleared by rst[RST] (names "CLK0".."CLK3", "CE0".."CE3",
// "RST0".."RST3"), synchronously or asynchronously after RESETMODE.
module MULT18X18D__fxshade_register #(
  parameter WIDTH = 1,
  parameter CLK = "NONE",
  parameter CE = "CE0",
  parameter RST = "RST0",
  parameter RESETMODE = "SYNC"
) (
  input wire [3:0] clk,
  input wire [3:0] ce,
  input wire [3:0] rst,
  input wire [WIDTH-1:0] d,
  output wire [WIDTH-1:0] q
);
  // The names are compared as strings of unequal widths.
  /* verilator lint_off WIDTHEXPAND */
  localparam integer CLK_INDEX = CLK == "NONE" ? -1 : CLK == "CLK0" ? 0 : CLK == "CLK1" ? 1
                               : CLK == "CLK2" ? 2 : CLK == "CLK3" ? 3 : -2;
  localparam integer CE_INDEX = CE == "CE0" ? 0 : CE == "CE1" ? 1 : CE == "CE2" ? 2
                              : CE == "CE3" ? 3 : -2;
  localparam integer RST_INDEX = RST == "RST0" ? 0 : RST == "RST1" ? 1 : RST == "RST2" ? 2
                               : RST == "RST3" ? 3 : -2;
  localparam integer ASYNC = RESETMODE == "ASYNC" ? 1 : RESETMODE == "SYNC" ? 0 : -1;
  /* verilator lint_on WIDTHEXPAND */
  generate
    if (CLK_INDEX == -1) begin : bypass
      assign q = d;
      /* verilator lint_off UNUSEDSIGNAL */
      wire unused = &{1'b0, clk, ce, rst};
      /* verilator lint_on UNUSEDSIGNAL */
    end else if (CLK_INDEX < 0) begin : unsupported_clk
      MULT18X18D_model_does_not_support_this_REG_CLK unsupported ();
    end else if (CE_INDEX < 0) begin : unsupported_ce
      MULT18X18D_model_does_not_support_this_REG_CE unsupported ();
    end else if (RST_INDEX < 0) begin : unsupported_rst
      MULT18X18D_model_does_not_support_this_REG_RST unsupported ();
    end else if (ASYNC < 0) begin : unsupported_resetmode
      MULT18X18D_model_does_not_support_this_RESETMODE unsupported ();
    end else begin : registered
      reg [WIDTH-1:0] value;
      initial value = {WIDTH{1'b0}};
      wire clock = clk[CLK_INDEX];
      wire enable = ce[CE_INDEX];
      wire reset = rst[RST_INDEX];
      if (ASYNC == 1) begin : async_reset
        always @(posedge clock or posedge reset)
          if (reset) value <= {WIDTH{1'b0}};
          else if (enable) value <= d;
      end else begin : sync_reset
        always @(posedge clock)
          if (reset) value <= {WIDTH{1'b0}};
          else if (enable) value <= d;
      end
      assign q = value;
    end
  endgenerate
endmodule
/* verilator lint_on DECLFILENAME */
