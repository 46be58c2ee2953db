"""Native fast-path speed: simulated closed-loop steps per second of the Verilator build
driven by its C++ main (sim.fastpath), excluding the build. Prints figures; asserts nothing.

    python benchmarks/native_speed.py [--steps N] [--repeats N] [--variants] [--callgrind]

Each measurement is one run of ``--steps`` steps (Nc = 1000) in the native main; its time
is the main's own (reset, the clocks and the trace file's writes, no process start-up),
wall and CPU. The median of ``--repeats`` runs per learner is quoted with the machine's
load (``uptime``) before and after, as the machine may be shared: on a loaded machine the
wall figure falls, the CPU one much less. ``--variants`` also builds the
closed loop with other Verilator and compiler flags (under build/fastpath-variants) and
measures each the same way.
"""

import argparse
import os
import statistics
import subprocess
import tempfile
import time

from model.params import Params
from sim import fastpath

_X = ("--x-assign", "fast", "--x-initial", "fast")
_BASE = ("-O3", "--noassert", "-Wno-fatal", "-Wno-lint", "-Wno-style")
_PAR = ("VM_PARALLEL_BUILDS=1", "OPT_SLOW=-O0", "OPT_GLOBAL=-O2")

#: name: (Verilator's flags, make variables); the default first.
VARIANTS = {
    "default": (fastpath.VERILATOR_FLAGS, fastpath.MAKE_VARS),
    "c++ -O2": (_BASE + _X, ("OPT_FAST=-O2", "OPT_GLOBAL=-O2")),
    "c++ -O3": (_BASE + _X, ("OPT_FAST=-O3", "OPT_GLOBAL=-O2")),
    "c++ -O0": (_BASE + _X, ("OPT_FAST=-O0", "OPT_GLOBAL=-O2")),
    "c++ -O2, one compiler run per file (slow code -O0)": (_BASE + _X, _PAR + ("OPT_FAST=-O2",)),
    "c++ -O1, x assign and initial as Verilator's default": (_BASE, fastpath.MAKE_VARS),
    "c++ -O1 -march=native": (_BASE + _X + ("-CFLAGS", "-march=native"), fastpath.MAKE_VARS),
}


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def measure(native, learner, steps, repeats, folder):
    """Per run: steps per second of wall time and of the process's CPU time."""
    walls, cpus = [], []
    for i in range(repeats):
        run = fastpath.Run(learner, 1000, i, steps, os.path.join(folder, "speed.trace"))
        rep, = fastpath.simulate(native, [run])
        walls.append(rep["steps"] / rep["sim_s"])
        cpus.append(rep["steps"] / rep["cpu_s"])
    return walls, cpus


def report(name, native, steps, repeats, learners):
    with tempfile.TemporaryDirectory() as folder:
        before = uptime()
        rows = {l: measure(native, l, steps, repeats, folder) for l in learners}
        after = uptime()
    built = f"built in {native.build_s:.0f} s" if native.build_s else "build reused"
    print(f"{name} ({native.folder.name}, {built})")
    for l, (walls, cpus) in rows.items():
        print(f"  {l:3s}: median {statistics.median(walls) / 1e6:.3f} M steps/s wall "
              f"(min {min(walls) / 1e6:.3f}, max {max(walls) / 1e6:.3f}), "
              f"{statistics.median(cpus) / 1e6:.3f} M per CPU second; {repeats} runs of "
              f"{steps} steps")
    print(f"  load before: {before}\n  load after:  {after}")
    return rows


def instructions(native, steps=20000):
    """Instructions per clock of one run under callgrind (valgrind), or None without it: a
    figure the machine's load does not change."""
    import shutil
    if not shutil.which("valgrind"):
        return None
    with tempfile.TemporaryDirectory() as folder:
        run = fastpath.Run("rp", 1000, 1, steps, os.path.join(folder, "speed.trace"))
        out = subprocess.run(["valgrind", "--tool=callgrind",
                              f"--callgrind-out-file={os.path.join(folder, 'cg.out')}",
                              str(native.binary)], input=run.line(), capture_output=True,
                             text=True)
    total = [line for line in out.stderr.splitlines() if "Collected" in line]
    rep = [line for line in out.stdout.splitlines() if line.startswith("{")]
    if not total or not rep:
        return None
    import json
    return int(total[-1].split()[-1]) / json.loads(rep[0])["clocks"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--learners", nargs="+", default=["q", "ppc", "rp"])
    ap.add_argument("--variants", action="store_true",
                    help="also build and measure the other flag sets")
    ap.add_argument("--callgrind", action="store_true",
                    help="also count the instructions per clock under valgrind's callgrind "
                         "(start-up included, over a 20,000-step run)")
    args = ap.parse_args()
    t = time.perf_counter()
    native = fastpath.build(Params())
    if native.build_s:
        print(f"build: {native.build_s:.1f} s")
    else:
        print(f"build: reused ({time.perf_counter() - t:.1f} s to generate the Verilog "
              f"and find it)")
    report("default: verilator " + " ".join(fastpath.VERILATOR_FLAGS) + "; make "
           + " ".join(fastpath.MAKE_VARS), native, args.steps, args.repeats, args.learners)
    if args.callgrind:
        ir = instructions(native)
        print(f"  instructions per clock (callgrind, rp): {ir:,.0f}" if ir else
              "  callgrind: not available")
    if args.variants:
        for name, (flags, make_vars) in VARIANTS.items():
            if name == "default":
                continue
            native = fastpath.build(Params(), root="build/fastpath-variants", flags=flags,
                                    make_vars=make_vars)
            report(name, native, args.steps, args.repeats, ["rp"])
            if args.callgrind:
                ir = instructions(native)
                if ir:
                    print(f"  instructions per clock (callgrind, rp): {ir:,.0f}")


if __name__ == "__main__":
    main()
