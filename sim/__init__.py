"""cocotb testbenches (issue 4)."""
