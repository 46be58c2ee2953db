"""One reader of the flow's gate-level netlists (qflow's Verilog: one cell a statement, its
pins connected by name, ``CELL NAME ( .PIN(net), ... );``), and what the flow reads off
them: the cells, the net each flip-flop drives, the pin that drives each net, and the
clock's tree."""

import re

__all__ = ["instances", "register_outputs", "net_drivers", "clock_tree"]

_INSTANCE = re.compile(r"^\s*([A-Z][A-Z0-9_]*)\s+(\S+)\s*\((.*?)\);", re.MULTILINE | re.DOTALL)
_CONNECTION = re.compile(r"\.(\w+)\(\s*([^()\s]+)\s*\)")


def instances(netlist_text):
    """``[(cell, instance, {pin: net})]``: every cell of the netlist, in its order."""
    return [(cell, name, dict(_CONNECTION.findall(pins)))
            for cell, name, pins in _INSTANCE.findall(netlist_text)]


def register_outputs(cells):
    """``{instance: net}``: the net each flip-flop drives (its register's name in the
    design, as the synthesis kept it); ``cells`` from :func:`instances`."""
    return {name: pins["Q"] for cell, name, pins in cells
            if cell.startswith("DFF") and "Q" in pins}


def net_drivers(cells, outputs):
    """``{net: "instance/pin"}``: the cell output that drives each net (``outputs``:
    ``{cell: {output pins}}``, :func:`flow.asic.activity.liberty_outputs`)."""
    return {net: f"{name}/{pin}" for cell, name, pins in cells if cell in outputs
            for pin, net in pins.items() if pin in outputs[cell]}


def clock_tree(cells, outputs, clock="clk"):
    """The instances of the clock's tree: the cells other than flip-flops that ``clock``
    reaches through cells other than flip-flops (qflow's buffers of its fanout)."""
    reached, tree, grown = {clock}, set(), True
    while grown:
        grown = False
        for cell, name, pins in cells:
            if name in tree or cell.startswith("DFF"):
                continue
            ins = {n for p, n in pins.items() if p not in outputs.get(cell, ())}
            if ins & reached:
                tree.add(name)
                reached |= {n for p, n in pins.items() if p in outputs.get(cell, ())}
                grown = True
    return tree
