"""The LSI flow (``make asic``, ``python -m flow.asic``): the core in OSU 0.18 um standard
cells through qflow (Yosys, graywolf, qrouter, magic, netgen) and OpenSTA, from the
generated Verilog to a routed, DRC- and LVS-checked layout, with gate-level simulations
against the golden model and power from the simulation's own switching activity.

The stages, each in a module of its own: :mod:`.designs` (what is built), :mod:`.tools`
(the Debian packages and their versions), :mod:`.project` (the qflow project and its
stages, each skipped when its inputs have not changed), :mod:`.timing` (the constraints
and OpenSTA), :mod:`.activity` (toggle counts into activities), :mod:`.reports` (reading
the tools' outputs), :mod:`.layout_png` (the picture), :mod:`.run` (the whole flow and its
summary). See docs/lsi.md.
"""
