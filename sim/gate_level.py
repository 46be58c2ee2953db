"""The cosimulation on a gate-level netlist: the core as a synthesis or layout flow wrote it
(standard cells), under Icarus Verilog with the cells' Verilog models, driven and checked by
the same testbench as ``make sim`` (:mod:`sim.cosim`).

The netlist's module is renamed ``learner_core_gates`` and wrapped in a module
``learner_core`` with the core's own ports, so the testbench sees the ports it knows. With an
SDF file the cells' delays are annotated on the netlist (Icarus's ``-gspecify`` and
``$sdf_annotate``) and the clock runs at the period the timing was analysed for; without
one the netlist is simulated without delays (zero-delay, as the synthesized netlist is
checked). A window of clocks can be dumped as VCD, every net of the netlist, for toggle
counts (:mod:`flow.asic.activity`).
"""

import hashlib
import re
import shutil
import time
from pathlib import Path

from cocotb_tools.runner import get_runner

from eda.lock import build_lock
from model.params import ParamError

__all__ = ["GATES_MODULE", "netlist_ports", "wrapper_verilog", "build", "DUMP_FILE"]

TOPLEVEL = "learner_core"
GATES_MODULE = "learner_core_gates"
#: The VCD a windowed dump writes, in the run's folder.
DUMP_FILE = "gates.vcd"

_MODULE = re.compile(r"^module\s+(\w+)\s*\(", re.MULTILINE)
_PORT = re.compile(r"^\s*(input|output)\s+(?:\[(\d+):(\d+)\]\s+)?(\w+)\s*;", re.MULTILINE)


def netlist_ports(text, module=TOPLEVEL):
    """The ports of ``module`` in a gate-level netlist: ``[(direction, name, msb, lsb)]``
    (``msb`` and ``lsb`` None for one bit), in the order declared."""
    found = [m for m in _MODULE.finditer(text) if m.group(1) == module]
    if not found:
        raise ParamError(f"the netlist has no module {module}")
    start = found[0].end()
    end = text.find("endmodule", start)
    body = text[start:end]
    ports = []
    for m in _PORT.finditer(body):
        direction, msb, lsb, name = m.groups()
        ports.append((direction, name, None if msb is None else int(msb),
                      None if lsb is None else int(lsb)))
    if not ports:
        raise ParamError(f"the netlist's module {module} declares no ports")
    return ports


def wrapper_verilog(ports, sdf=None, dump=None):
    """The module ``learner_core`` around the renamed netlist: the same ports, an instance
    ``gates`` of :data:`GATES_MODULE`; with ``sdf``, the delays annotated on it at time 0;
    with ``dump``, ``$dumpvars`` of the netlist's nets into :data:`DUMP_FILE`, from the
    rise of the wrapper's ``waves_on`` to its fall (the testbench's
    :class:`sim.waves.Window`)."""
    lines = ["`timescale 1ns/1ps",
             f"module {TOPLEVEL}({', '.join(name for _, name, _, _ in ports)});"]
    for direction, name, msb, lsb in ports:
        width = "" if msb is None else f"[{msb}:{lsb}] "
        lines.append(f"  {direction} {width}{name};")
    connections = ", ".join(f".{name}({name})" for _, name, _, _ in ports)
    lines.append(f"  {GATES_MODULE} gates({connections});")
    if sdf is not None:
        lines.append(f'  initial $sdf_annotate("{sdf}", gates);')
    if dump:
        lines += ["  reg waves_on = 1'b0;",
                  f'  always @(posedge waves_on) begin $dumpfile("{DUMP_FILE}"); '
                  f'$dumpvars(1, gates); end',
                  # (not at time 0, where the register's first value reads as a fall)
                  "  always @(negedge waves_on) if ($time > 0) $dumpoff;"]
    lines.append("endmodule")
    return "\n".join(lines) + "\n"


def build(netlist, cell_models, root, sdf=None, clock_ps=10_000, dump=False):
    """Build a gate-level netlist for the cosimulation under Icarus Verilog.

    Parameters
    ----------
    netlist : path
        Verilog of standard cells with a module ``learner_core`` (the core's ports).
    cell_models : path
        The cells' Verilog models.
    root : path
        Where the build folder goes (one per netlist, models, SDF and options).
    sdf : path or None
        Delays to annotate; without it the netlist runs without delays.
    clock_ps : int
        The clock period the testbench runs; with an SDF, the period the timing was
        analysed for.
    dump : bool
        Build with a VCD dump of every net of the netlist, switched by the testbench.

    Returns
    -------
    The runner, the build folder, the build time in seconds (0 when reused) and what the
    testbench needs to know of the build (as :func:`sim.runner.build`).
    """
    if shutil.which("iverilog") is None:
        raise ParamError("gate-level simulation needs Icarus Verilog (iverilog): "
                         "apt-get install iverilog")
    text = Path(netlist).read_text()
    ports = netlist_ports(text)
    renamed = _MODULE.sub(lambda m: (f"module {GATES_MODULE} (" if m.group(1) == TOPLEVEL
                                     else m.group(0)), text)
    sdf_text = Path(sdf).read_text() if sdf is not None else ""
    models = Path(cell_models).read_text()
    key = hashlib.sha256("\0".join((renamed, models, sdf_text, str(clock_ps), str(dump)))
                         .encode()).hexdigest()[:12]
    build_dir = Path(root, f"build-gates-{key}").resolve()
    files = {"gates.v": renamed, "cells.v": models,
             "top.v": wrapper_verilog(ports, sdf=str(build_dir / "delays.sdf") if sdf else None,
                                      dump=dump)}
    if sdf is not None:
        files["delays.sdf"] = sdf_text
    runner = get_runner("icarus")
    t = time.perf_counter()
    with build_lock(build_dir):
        fresh = not (build_dir / "built").exists()
        if fresh:
            build_dir.mkdir(parents=True, exist_ok=True)
            for name, content in files.items():
                (build_dir / name).write_text(content)
            runner.build(sources=[build_dir / n for n in ("top.v", "gates.v", "cells.v")],
                         hdl_toplevel=TOPLEVEL, build_dir=build_dir,
                         build_args=["-gspecify"] if sdf is not None else [],
                         timescale=("1ns", "1ps"), always=True,
                         log_file=build_dir / "build.log")
            (build_dir / "built").write_text("")
    outputs = [name for direction, name, _, _ in ports if direction == "output"]
    debug = {"fsm": {}, "outputs": outputs, "clock_ps": int(clock_ps),
             # with delays: read a ready only after its logic had a quarter period
             "settle_ps": int(clock_ps) // 4 if sdf is not None else 1000,
             "settle_always": sdf is not None, "gate_dump": bool(dump)}
    return runner, build_dir, (time.perf_counter() - t) if fresh else 0.0, debug
