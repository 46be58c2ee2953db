"""Where the power goes: OpenSTA's power of every cell (``report_power -instances``),
summed over the parts of the design an LSI designer would change: the memories'
flip-flops (clock gating of their rows, or an SRAM), the other flip-flops, the clock's
tree, and the logic."""

import re

from .netlist import clock_tree, register_outputs

__all__ = ["parse_instance_power", "power_by_part", "PARTS"]

_WATTS = r"(-?[\d.]+(?:e[-+]?\d+)?)"
_ROW = re.compile(rf"^\s*{_WATTS}\s+{_WATTS}\s+{_WATTS}\s+{_WATTS}\s+(\S+)\s*$",
                  re.MULTILINE | re.IGNORECASE)

#: The parts, in the order reported: a flip-flop belongs to the first whose prefix its
#: register's name (the net it drives) has.
PARTS = (("q_table_flip_flops", "qtable"), ("rp_memory_flip_flops", "rp_memory"),
         ("trace_buffer_flip_flops", "trace_buffer"), ("other_flip_flops", ""))


def parse_instance_power(text):
    """``{instance: (internal, switching, leakage, total)}`` in mW from
    ``report_power -instances`` (which prints watts)."""
    return {m.group(5): tuple(float(v) * 1e3 for v in m.groups()[:4])
            for m in _ROW.finditer(text)}


def power_by_part(instance_power, cells, outputs):
    """``{part: {cells, internal, switching, leakage, total}}`` (mW) over
    :data:`PARTS`, ``clock_tree`` and ``logic`` (every other cell); ``cells`` from
    :func:`flow.asic.netlist.instances`, ``outputs`` the cells' output pins."""
    registers = register_outputs(cells)
    tree = clock_tree(cells, outputs)
    names = [p for p, _ in PARTS] + ["clock_tree", "logic"]
    parts = {p: {"cells": 0, "internal": 0.0, "switching": 0.0, "leakage": 0.0, "total": 0.0}
             for p in names}
    for _, name, _ in cells:
        if name in registers:
            part = next(p for p, prefix in PARTS if registers[name].startswith(prefix))
        else:
            part = "clock_tree" if name in tree else "logic"
        figures = instance_power.get(name)
        parts[part]["cells"] += 1
        if figures is not None:
            for key, value in zip(("internal", "switching", "leakage", "total"), figures):
                parts[part][key] += value
    return {p: {k: (round(v, 6) if isinstance(v, float) else v) for k, v in f.items()}
            for p, f in parts.items()}
