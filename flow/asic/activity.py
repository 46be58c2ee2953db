"""Switching activity from a gate-level simulation, for OpenSTA's power.

This OpenSTA (2.0.17) reads no VCD or SAIF: activity is given per pin, as
``set_power_activity -pins ... -activity A -duty D``, where ``A`` is transitions per clock
period and ``D`` the fraction of time the signal is high. :func:`toggle_counts` reads a VCD of
the netlist's nets (:mod:`sim.gate_level`) and counts each bit's transitions and time high;
:func:`activity_tcl` gives every net's figures to the pin that drives it (a cell's output,
read off the netlist with the cells' output pins from the liberty) or, for an input port, to
the port. A net the dump does not hold falls back to OpenSTA's default and is counted.
"""

import re

from .reports import liberty_cells

__all__ = ["toggle_counts", "liberty_outputs", "wire_loads", "activity_tcl"]

_VAR = re.compile(r"\$var\s+\w+\s+(\d+)\s+(\S+)\s+(\S+)(?:\s+\[(\d+)(?::(\d+))?\])?\s+\$end")


def toggle_counts(vcd_path):
    """``(bits, span)``: for each bit of each net in the VCD, ``{name: (toggles, duty)}``
    (``name`` as the netlist writes a bit, ``bus[3]``; ``duty`` the fraction of the dump's
    time it was high), and the time the dump spans in its own units. A toggle is a change
    between 0 and 1; X and Z are neither high nor toggles."""
    with open(vcd_path) as vcd:
        header = []
        for line in vcd:
            if line.startswith("$enddefinitions"):
                break
            header.append(line)
        return _count(_codes("".join(header)), vcd)


def _codes(header):
    """The VCD header's identifier codes: ``{code: [bit names, msb first]}``."""
    codes = {}                                  # code -> [bit names, msb first]
    for m in _VAR.finditer(header):
        width, code, name, msb, lsb = int(m.group(1)), m.group(2), m.group(3), m.group(4), \
            m.group(5)
        if width == 1 and msb is None:
            names = [name]
        elif width == 1:
            names = [f"{name}[{msb}]"]
        else:
            hi, lo = int(msb), int(lsb)
            step = -1 if hi >= lo else 1
            names = [f"{name}[{i}]" for i in range(hi, lo + step, step)]
        codes[code] = names
    return codes


def _count(codes, lines):
    """Each bit's toggles and duty over the value changes in ``lines``."""
    state = {n: "x" for names in codes.values() for n in names}
    since = {n: 0 for n in state}
    toggles = {n: 0 for n in state}
    high = {n: 0 for n in state}
    now = start = None
    pending = ""

    def change(name, value):
        old = state[name]
        if old == "1":
            high[name] += now - since[name]
        if old in "01" and value in "01" and old != value:
            toggles[name] += 1
        state[name] = value
        since[name] = now

    expect_code = False                         # the token after a vector's value
    for token in (t for line in lines for t in line.split()):
        c = token[0]
        if expect_code:
            expect_code = False
            names = codes.get(token)
            if names is not None:
                bits = pending.rjust(len(names), "0" if pending[0] in "01" else pending[0])
                for n, v in zip(names, bits[-len(names):]):
                    if v != state[n]:
                        change(n, v)
        elif c == "#":
            now = int(token[1:])
            if start is None:
                start = now
        elif c in "01xzXZ" and token[1:] in codes:
            change(codes[token[1:]][0], c.lower())
        elif c in "bB":
            pending, expect_code = token[1:].lower(), True
    if now is None:
        return {}, 0
    for n, v in state.items():
        if v == "1":
            high[n] += now - since[n]
    span = now - start
    return {n: (toggles[n], high[n] / span if span else 0.0) for n in state}, span


def liberty_outputs(liberty_text):
    """``{cell: {output pins}}`` of a liberty file."""
    return {name: {pin.group(1)
                   for pin in re.finditer(r"\bpin\s*\(\s*\"?(\w+)\"?\s*\)\s*\{([^{}]*)", body)
                   if re.search(r"direction\s*:\s*output", pin.group(2))}
            for name, body in liberty_cells(liberty_text)}


def wire_loads(rc_text):
    """``{driver pin: wire capacitance in pF}`` from qrouter's RC file: each line a routed
    net, ``NAME 1 DRIVER/PIN N`` and then its RC tree as ``( R C ...`` groups; the net's
    wire capacitance is the sum of its groups' C."""
    loads = {}
    for line in rc_text.splitlines():
        words = line.split()
        if len(words) < 4 or "/" not in words[2]:
            continue
        total = 0.0
        for i, word in enumerate(words[:-2]):
            if word == "(":
                try:
                    float(words[i + 1])
                    total += float(words[i + 2])
                except ValueError:
                    continue
        loads[words[2]] = total
    return loads


def activity_tcl(bits, clocks, drivers, input_ports):
    """OpenSTA's ``set_power_activity`` lines for ``bits`` (:func:`toggle_counts`) over
    ``clocks`` clock periods: each driven net's figures on its driver pin, each input
    port's on the port (the clock is left to OpenSTA: it knows a clock toggles twice a
    period). Returns ``(text, counts)``: ``counts`` says how many nets were given from the
    dump and how many driven nets the dump did not hold (OpenSTA's default for them)."""
    lines, given = [], 0
    for net, pin in sorted(drivers.items()):
        if net not in bits:
            continue
        toggles, duty = bits[net]
        lines.append(f"set_power_activity -pins [get_pins {{{pin}}}] "
                     f"-activity {toggles / clocks:.6g} -duty {duty:.6g}")
        given += 1
    for port in input_ports:
        if port in bits and port != "clk":
            toggles, duty = bits[port]
            lines.append(f"set_power_activity -input_ports [get_ports {{{port}}}] "
                         f"-activity {toggles / clocks:.6g} -duty {duty:.6g}")
    missing = sum(1 for net in drivers if net not in bits)
    return "\n".join(lines) + "\n", {"nets_from_simulation": given,
                                     "nets_defaulted": missing}
