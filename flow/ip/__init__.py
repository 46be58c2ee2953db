"""The learner core as IP (``make ip``, ``python -m flow.ip``): the AXI4-Stream wrapper, the
FuseSoC core file and its simulation target, and the datasheet, written beside the core's
Verilog, port map and instance template (see :mod:`flow.ip.build`)."""
