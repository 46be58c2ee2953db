"""The core's state in bits and its burst lengths, read off the generated Verilog:
``python -m flow.report [--set NAME=VALUE]``.

Memories are the arrays Yosys writes (``reg [W-1:0] name [D-1:0]``); registers are the
flip-flops it writes with a reset value (``reg [W-1:0] name = ...``), per module.
"""

import argparse
import re
import sys

from hdl.core.learner_core import burst_cycles
from model.params import Params, ParamError

from .generate import core_verilog

__all__ = ["state_bits", "main"]

_MODULE = re.compile(r"^module \\?(\S+?)\s*\(")
_MEMORY = re.compile(r"^\s*reg (?:\[(\d+):0\] )?(\S+) \[(\d+):0\];")
_REGISTER = re.compile(r"^\s*reg (?:signed )?(?:\[(\d+):0\] )?(\S+)\s*=")


def state_bits(text):
    """``{"memories": {name: (width, depth)}, "registers": {module: bits}}``."""
    memories, registers = {}, {}
    module = None
    for line in text.splitlines():
        if (mo := _MODULE.match(line)):
            module = mo.group(1)
            registers.setdefault(module, 0)
        elif (mo := _MEMORY.match(line)):
            width = int(mo.group(1)) + 1 if mo.group(1) else 1
            memories[f"{module}.{mo.group(2)}"] = (width, int(mo.group(3)) + 1)
        elif (mo := _REGISTER.match(line)):
            if mo.group(2).startswith("\\$auto$verilog_backend"):
                continue            # the backend's trigger for `always @*`, not a flip-flop
            registers[module] += int(mo.group(1)) + 1 if mo.group(1) else 1
    return {"memories": memories, "registers": registers}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m flow.report", description=__doc__)
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", default=[])
    args = ap.parse_args(argv)
    try:
        params = Params().replace(**dict(Params.parse_assignment(a) for a in args.set))
        bits = state_bits(core_verilog(params))
    except ParamError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print("| memory | width | depth | bits |\n|---|---:|---:|---:|")
    for name, (w, d) in bits["memories"].items():
        print(f"| {name} | {w} | {d} | {w * d} |")
    print("\n| module | register bits |\n|---|---:|")
    for name, b in bits["registers"].items():
        if b:
            print(f"| {name} | {b} |")
    mem = sum(w * d for w, d in bits["memories"].values())
    reg = sum(bits["registers"].values())
    print(f"\nmemory {mem} bits, registers {reg} bits, total {mem + reg} bits")
    print("\n| burst | extra clocks |\n|---|---:|")
    for name, c in burst_cycles(params).items():
        print(f"| {name} | {c} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
