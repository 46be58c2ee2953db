"""The flows that run tools on the hardware of :mod:`hdl`: Verilog generation and the port
map, synthesis with its harnesses, tool runs and reports, bitstreams and programming, and the LSI flow (:mod:`flow.asic`)."""
