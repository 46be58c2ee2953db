"""Cosimulation speed: build time and simulated steps per second under each simulator, and
where the time of a step goes. Prints figures; asserts nothing.

    python benchmarks/cosim_speed.py [--steps N] [--icarus-steps N]

Steps per second are measured inside the simulation (the testbench's loop), so they
exclude the build and the simulator's start-up.
"""

import argparse
import json
import tempfile
from pathlib import Path

from sim.config import CosimConfig
from sim.runner import TOPLEVEL, build, cosimulate
from model.params import Params


def overhead(simulator, clocks, root):
    runner, build_dir, _, _ = build(simulator, Params(), root)
    out = Path(root, f"overhead-{simulator}").resolve()
    out.mkdir(parents=True, exist_ok=True)
    runner.test(test_module="sim.overhead", hdl_toplevel=TOPLEVEL, hdl_toplevel_lang="verilog",
                build_dir=build_dir, test_dir=out, timescale=("1ns", "1ps"),
                extra_env={"RP_OVERHEAD_CLOCKS": str(clocks)}, log_file=out / "sim.log")
    return {name: json.loads((out / f"overhead_{name}.json").read_text())
            for name in ("edges", "signals")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="steps under Verilator")
    ap.add_argument("--icarus-steps", type=int, default=5000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as root:
        print(f"{'simulator':10s} {'build s':>8s} {'steps':>7s} {'steps/s':>9s} "
              f"{'us/step':>8s} {'edge':>6s} {'signals':>8s} {'model':>6s} {'rest':>6s}")
        for simulator, steps in (("verilator", args.steps), ("icarus", args.icarus_steps)):
            cfg = CosimConfig(steps=steps, out_dir=str(Path(root, f"run-{simulator}")))
            s = cosimulate(cfg, simulator, root=root)
            per_step = 1e6 * s["wall_s"] / s["steps"]
            o = overhead(simulator, s["cycles"], root)
            edge = 1e6 * o["edges"]["wall_s"] / s["steps"]
            signals = 1e6 * o["signals"]["wall_s"] / s["steps"] - edge
            model = 1e6 * s["model_and_checker_s"] / s["steps"]
            rest = per_step - edge - signals - model
            print(f"{simulator:10s} {s['build_s']:8.1f} {s['steps']:7d} "
                  f"{s['steps_per_s']:9,d} {per_step:8.1f} {edge:6.1f} {signals:8.1f} "
                  f"{model:6.1f} {rest:6.1f}")
    print("us/step: wall time of one step; edge: awaiting the clock edge in cocotb (and the "
          "simulator advancing a clock); signals: reading and writing the ports; model: the "
          "golden model, the world and the checker; rest: the testbench's own logic.")


if __name__ == "__main__":
    main()
