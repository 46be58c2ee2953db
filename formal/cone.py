"""Structural checks on a netlist: what an output depends on within one clock.

Yosys flattens the design and writes it as JSON (:data:`SCRIPT`); :func:`cone` walks back
from an output's bits through the combinational cells and stops at the state: flip-flops,
the registered read ports of memories, and the inputs. A memory read port without a clock
(combinational) passes on to its address and to the memory's contents (a state leaf named
after the memory).

Two uses: "no valid depends on a ready" (the ready inputs are not in the cone of a valid),
and "the action's payload is a function of these registers only" (the state leaves of its
cone are among them), which with the formal proof that those registers hold still while
the action waits proves that the payload holds still (a proof in two parts that the solver
finds much easier than the payload compared with itself).
"""

import json

__all__ = ["SCRIPT", "FF_TYPES", "Netlist", "cone"]

SCRIPT = ("read_rtlil design.il\nhierarchy -top top\nproc\nflatten\nmemory_collect\n"
          "opt_clean\nwrite_json netlist.json\n")

FF_TYPES = {"$dff", "$dffe", "$sdff", "$sdffe", "$sdffce", "$adff", "$adffe", "$aldff",
            "$aldffe", "$dffsr", "$dffsre", "$ff", "$_DFF_P_", "$_DFF_N_"}


def _bits(value):
    return [b for b in value if isinstance(b, int)]


class Netlist:
    """The top module of a Yosys JSON netlist, indexed by bit."""

    def __init__(self, text, top="top"):
        data = json.loads(text)
        mod = data["modules"][top]
        self.ports = mod["ports"]
        self.driver = {}            # bit -> (cell name, output port)
        self.cells = mod["cells"]
        for name, cell in self.cells.items():
            for port, direction in cell.get("port_directions", {}).items():
                if direction == "output":
                    for i, b in enumerate(cell["connections"][port]):
                        if isinstance(b, int):
                            self.driver[b] = (name, port, i)
        self.names = {}             # bit -> public net names
        self.bits_of = {}
        for name, net in mod["netnames"].items():
            public = not net.get("hide_name")
            self.bits_of[name] = _bits(net["bits"])
            for b in _bits(net["bits"]):
                if public:
                    self.names.setdefault(b, []).append(name)
        self._ff_bits = {}
        self.input_bit = {}
        for name, port in self.ports.items():
            if port["direction"] == "input":
                for b in _bits(port["bits"]):
                    self.input_bit[b] = name

    def cone(self, net):
        """The leaves that net ``net`` depends on within one clock: a set of keys,
        ``("ff", cell)`` for a flip-flop, ``("port", cell, i)`` for a memory's clocked read
        port ``i``, ``("memory", cell)`` for a memory's contents (through a combinational
        read port) and ``("input", name)`` for an input port. :meth:`describe` names them."""
        todo = list(self.bits_of[net])
        seen = set()
        leaves = set()
        while todo:
            b = todo.pop()
            if b in seen:
                continue
            seen.add(b)
            if b in self.input_bit:
                leaves.add(("input", self.input_bit[b]))
                continue
            if b not in self.driver:
                continue            # undriven: no dependency
            name, port, index = self.driver[b]
            cell = self.cells[name]
            kind = cell["type"]
            if kind in FF_TYPES:
                leaves.add(("ff", name))
                self._ff_bits.setdefault(name, set()).add(b)
            elif kind == "$mem_v2":
                todo += self._mem_read(name, cell, index, leaves)
            else:
                for p, direction in cell.get("port_directions", {}).items():
                    if direction == "input":
                        todo += _bits(cell["connections"][p])
        return leaves

    def describe(self, key):
        """A leaf's name: the net a flip-flop drives, ``memory M read port i``, ``memory M``,
        ``input N``."""
        if key[0] == "ff":
            cell = self.cells[key[1]]
            q = _bits(cell["connections"]["Q"])
            names = sorted({n for b in q for n in self.names.get(b, [])},
                           key=lambda n: (n.count("."), len(n), n))
            return names[0] if names else key[1]
        if key[0] == "port":
            return f"memory {_memid(self.cells[key[1]]['parameters'])} read port {key[2]}"
        if key[0] == "memory":
            return f"memory {_memid(self.cells[key[1]]['parameters'])}"
        return f"input {key[1]}"

    def _mem_read(self, name, cell, index, leaves):
        """A memory's output bit: a leaf if its read port is clocked, else its address
        and the memory's contents."""
        params = cell["parameters"]
        width = _int(params["WIDTH"])
        n_ports = _int(params["RD_PORTS"])
        clocked = _bitvec(params["RD_CLK_ENABLE"], n_ports)
        abits = _int(params["ABITS"])
        i = index // width
        if clocked[i]:
            leaves.add(("port", name, i))
            return []
        leaves.add(("memory", name))
        return _bits(cell["connections"]["RD_ADDR"][i * abits:(i + 1) * abits])


def _int(value):
    return int(value, 2) if isinstance(value, str) else int(value)


def _bitvec(value, n):
    if isinstance(value, str):
        return [value[len(value) - 1 - i] == "1" for i in range(n)]
    return [bool(value >> i & 1) for i in range(n)]


def _memid(params):
    return params.get("MEMID", "?").lstrip("\\")


def cone(text, net, top="top"):
    """:meth:`Netlist.cone` of ``net`` in the JSON netlist ``text``, described."""
    netlist = Netlist(text, top)
    return sorted(netlist.describe(k) for k in netlist.cone(net))


def independent(text, outputs, inputs, top="top"):
    """Problems (an empty list: none) with "no net of ``outputs`` depends on a net of
    ``inputs`` within one clock"."""
    netlist = Netlist(text, top)
    problems = []
    for out in outputs:
        hit = sorted(name for kind, *rest in netlist.cone(out) if kind == "input"
                     for name in rest if name in inputs)
        problems += [f"{out} depends on {name} within a clock" for name in hit]
    return problems


def computed_from(text, output, nets, top="top"):
    """Problems with "net ``output`` is computed, within one clock, from the state behind
    ``nets`` only (and from no input)": the leaves of its cone that are not leaves of the
    cones of ``nets``."""
    netlist = Netlist(text, top)
    missing = [n for n in (output, *nets) if n not in netlist.bits_of]
    if missing:
        return [f"no net named {n} in the netlist" for n in missing]
    allowed = set()
    for net in nets:
        allowed |= netlist.cone(net)
    extra = netlist.cone(output) - allowed
    return [f"{output} depends on {netlist.describe(k)}" for k in sorted(extra)]
