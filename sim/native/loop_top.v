// The native fast path's top: the closed loop (closed_loop, generated with Nc an input)
// behind registers on every input, reset included. Verilator evaluates the logic an input
// reaches again on every eval() (its "input combinational" region), and in the closed loop
// nearly all of it depends on rst and nc; behind these registers it depends on state only
// and is evaluated once per clock. The registers delay the reset and the run's settings by
// one clock, which changes no record (loop_main.cpp clocks them in before it counts).
module loop_top (
  input clk,
  input rst,
  input [1:0] learner,
  input [30:0] seed,
  input [30:0] world_seed,
  input [31:0] nc,
  output trace__valid,
  output [`TRACE_BITS-1:0] trace__payload
);
  reg rst_q = 1'b1;
  reg [1:0] learner_q = 2'd0;
  reg [30:0] seed_q = 31'd0;
  reg [30:0] world_seed_q = 31'd0;
  reg [31:0] nc_q = 32'd0;
  always @(posedge clk) begin
    rst_q <= rst;
    learner_q <= learner;
    seed_q <= seed;
    world_seed_q <= world_seed;
    nc_q <= nc;
  end
  closed_loop loop (
    .clk(clk), .rst(rst_q), .learner(learner_q), .seed(seed_q), .world_seed(world_seed_q),
    .nc(nc_q), .trace__valid(trace__valid), .trace__payload(trace__payload)
  );
endmodule
