// The native fast path's top for the multi-learner loop (multi_loop, hdl.multi.loop.MultiLoop
// generated with its learners): every input behind a register, reset included, as in
// loop_top.v (Verilator then evaluates the logic once per clock), and the trace payload
// split into the learner's index and its record (the closed loop's record, so that
// loop_layout.h's copy_record serves both mains). LEARNER_BITS and TRACE_BITS are defined
// on Verilator's command line.
module multi_top (
  input clk,
  input rst,
  input cfg_we,
  input [`LEARNER_BITS-1:0] cfg_addr,
  input [95:0] cfg,
  input start,
  output running,
  output trace__valid,
  output [`LEARNER_BITS-1:0] trace_learner,
  output [`TRACE_BITS-1:0] trace__payload
);
  reg rst_q = 1'b1;
  reg cfg_we_q = 1'b0;
  reg [`LEARNER_BITS-1:0] cfg_addr_q = 0;
  reg [95:0] cfg_q = 96'd0;
  reg start_q = 1'b0;
  always @(posedge clk) begin
    rst_q <= rst;
    cfg_we_q <= cfg_we;
    cfg_addr_q <= cfg_addr;
    cfg_q <= cfg;
    start_q <= start;
  end
  wire [`LEARNER_BITS+`TRACE_BITS-1:0] payload;
  wire [`LEARNERS-1:0] errors;
  multi_loop loop (
    .clk(clk), .rst(rst_q), .cfg_we(cfg_we_q), .cfg_addr(cfg_addr_q), .cfg(cfg_q),
    .start(start_q), .running(running), .errors(errors), .trace__valid(trace__valid),
    .trace__payload(payload)
  );
  assign trace_learner = payload[`LEARNER_BITS-1:0];
  assign trace__payload = payload[`LEARNER_BITS+`TRACE_BITS-1:`LEARNER_BITS];
endmodule
