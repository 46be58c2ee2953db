"""Building the generated Verilog for a simulator and running the cosimulation on it, through
cocotb's Python runner (``cocotb_tools.runner``)."""

import hashlib
import json
import re
import os
import shutil
import time
from pathlib import Path

from cocotb_tools.runner import get_runner
from cocotb_tools.check_results import get_results

from eda.verilator import verilator_env
from hdl.generate import core_verilog
from model.params import ParamError

from .config import SIMULATORS, CosimConfig

__all__ = ["default_simulator", "icarus_compatible", "build", "cosimulate"]

TOPLEVEL = "learner_core"
_TRIGGER = re.compile(r"^(\s*)reg (\\\$auto\$verilog_backend\S*) += 0;$", re.MULTILINE)


def default_simulator():
    """Verilator (the PyPI package's) where it works, Icarus Verilog otherwise."""
    try:
        env = verilator_env()
    except RuntimeError:
        return "icarus"
    if shutil.which("verilator", path=env["PATH"]) and shutil.which("perl") \
            and shutil.which("make"):
        return "verilator"
    return "icarus"


def icarus_compatible(text):
    """The generated Verilog with Yosys's time-zero trigger made to fire under Icarus.

    Yosys makes every ``always @*`` block read a dummy register initialised to 0, so that
    simulators run the block at time zero. Icarus Verilog does not see that initialisation
    as an event, so a block whose inputs do not change after power-up (the controller's
    outputs in its first state, say) stays X. Here the register also changes one time unit
    after time zero, before the first clock edge, which runs every such block once. Only the
    Icarus build uses this text; what it changes is the dummy register alone.
    """
    return _TRIGGER.sub(lambda mo: f"{mo.group(0)}\n{mo.group(1)}initial #1 {mo.group(2)} = 1;",
                        text)


def _use_verilator():
    os.environ.update(verilator_env())


def build(simulator, params, root="build/sim", waves=False):
    """Generate the core's Verilog for ``params`` and build it for ``simulator``; the build
    is kept (by parameters, simulator and waves) and reused. Returns the runner, the build
    folder and the build time in seconds (0 when reused)."""
    if simulator not in SIMULATORS:
        raise ParamError(f"simulator {simulator!r}: must be one of {', '.join(SIMULATORS)}")
    text = core_verilog(params, TOPLEVEL)
    if simulator == "icarus":
        text = icarus_compatible(text)
    key = hashlib.sha256(text.encode()).hexdigest()[:12]
    build_dir = Path(root, f"build-{simulator}-{key}{'-waves' if waves else ''}").resolve()
    source = build_dir / f"{TOPLEVEL}.v"
    if simulator == "verilator":
        _use_verilator()
    runner = get_runner(simulator)
    stamp = build_dir / "built"
    t = time.perf_counter()
    fresh = not stamp.exists()
    if fresh:
        build_dir.mkdir(parents=True, exist_ok=True)
        source.write_text(text)
        build_args = ["-Wno-fatal", "-O3"] if simulator == "verilator" else []
        runner.build(sources=[source], hdl_toplevel=TOPLEVEL, build_dir=build_dir,
                     build_args=build_args, timescale=("1ns", "1ps"), waves=waves,
                     always=True, log_file=build_dir / "build.log")
        stamp.write_text("")
    return runner, build_dir, (time.perf_counter() - t) if fresh else 0.0


def cosimulate(cfg, simulator=None, waves=False, root="build/sim", quiet=True):
    """Run ``cfg`` (a :class:`~sim.config.CosimConfig`) on ``simulator``; return the summary
    the testbench wrote, with the simulator and the build time added. A mismatch makes the
    testbench fail: under pytest the runner then exits; elsewhere the summary says so.
    With ``quiet``, the simulator's output goes to ``sim.log`` only."""
    simulator = simulator or default_simulator()
    runner, build_dir, build_s = build(simulator, cfg.make_params(), root, waves)
    out = Path(cfg.out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    if summary_path.exists():
        summary_path.unlink()
    cfg = CosimConfig(**{**cfg.__dict__, "out_dir": str(out)})
    env = {**cfg.to_env(), "RP_COSIM_SIMULATOR": simulator}
    results = runner.test(test_module="sim.cosim", hdl_toplevel=TOPLEVEL, hdl_toplevel_lang="verilog",
                          build_dir=build_dir, test_dir=out, extra_env=env, waves=waves,
                          timescale=("1ns", "1ps"), results_xml=str(out / "results.xml"),
                          log_file=out / "sim.log" if quiet else None)
    if not summary_path.exists():
        raise RuntimeError(f"the simulation wrote no summary; see {out / 'sim.log'}")
    summary = json.loads(summary_path.read_text())
    if waves:
        # Icarus dumps beside its build, Verilator where the test runs.
        for found in (build_dir / f"{TOPLEVEL}.fst", out / "dump.vcd"):
            if found.exists():
                target = out / f"waves{found.suffix}"
                shutil.move(found, target)
                summary["waves"] = str(target)
    summary["simulator"] = simulator
    summary["build_s"] = round(build_s, 2)
    tests, failed = get_results(Path(results))
    summary["testbench_failed"] = bool(failed)
    summary_path.write_text(json.dumps(summary, indent=1) + "\n")
    return summary
