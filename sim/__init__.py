"""cocotb cosimulation of the generated Verilog against the golden model."""
