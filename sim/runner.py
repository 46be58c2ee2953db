"""Building the generated Verilog for a simulator and running the cosimulation on it, through
cocotb's Python runner (``cocotb_tools.runner``)."""

import contextlib
import dataclasses
import hashlib
import json
import os
import re
import shutil
import sys
import time
from pathlib import Path

from cocotb_tools.runner import VerilatorControlFile, get_runner

from eda.lock import build_lock
from eda.verilator import verilator_env
from flow import generate
from flow.generate import icarus_compatible
from model.output import manifest, write_atomic
from model.params import ParamError

from . import waves as wavefiles
from .config import DEBUG_ENV, SIMULATORS, CosimConfig

__all__ = ["default_simulator", "strip_initial_values", "build",
           "cosimulate", "cosimulate_many"]

TOPLEVEL = "learner_core"
#: Set to 1 (the test suite does), Verilator builds skip the C++ optimisation: the build
#: costs about a third less CPU, and the runs, whose time goes to cocotb, hardly slow down.
QUICK_BUILD_ENV = "RP_VERILATOR_QUICK_BUILD"
QUICK_MAKE_FLAGS = ("OPT_FAST=-O0", "OPT_SLOW=-O0", "OPT_GLOBAL=-O0")
#: The files a run writes in its folder, removed before the next run there.
STALE_OUTPUTS = ("summary.json", "trace_core.tsv", "trace_model.tsv", "fig3_cosim.png",
                 "waves.fst", "waves.gtkw", "waves.vcd", "results.xml")
_INITIAL_BLOCK = re.compile(r"^\s*initial begin\n.*?^\s*end\n", re.MULTILINE | re.DOTALL)
_REG_INIT = re.compile(r"^(\s*reg\b[^=;]*?)\s*=\s*[^;]+;$", re.MULTILINE)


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


def strip_initial_values(text):
    """The generated Verilog with every initial value taken out: the ``initial`` blocks (the
    memories' contents) and the registers' initialisers, all but Yosys's time-zero trigger
    (:func:`flow.generate.icarus_compatible`). Under a 4-state simulator every register and
    memory word then starts as X, as in silicon, and only the reset and the clear give them
    values."""
    text = _INITIAL_BLOCK.sub("", text)

    def drop(mo):
        # (a space before the semicolon ends an escaped identifier)
        return mo.group(0) if "$auto$verilog_backend" in mo.group(1) else f"{mo.group(1)} ;"
    text = _REG_INIT.sub(drop, text)
    return text


def _use_verilator():
    os.environ.update(verilator_env())


@contextlib.contextmanager
def _environ(**values):
    """The process's environment with ``values`` for the ``with`` block (``None``: the
    variable unset), restored after it."""
    saved = {name: os.environ.get(name) for name in values}

    def put(items):
        for name, value in items:
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    put(values.items())
    try:
        yield
    finally:
        put(saved.items())


#: cocotb's runner without its ``WAVES`` variable, which overrides its ``waves`` argument
#: (``make sim WAVES=1`` exports it): here the project decides what is dumped.
NO_COCOTB_WAVES = {"WAVES": None}


def build(simulator, params, root="build/sim", waves=False, strip=False, waves_all=False):
    """Generate the core's Verilog for ``params`` and build it for ``simulator``; with
    ``strip``, without its initial values (:func:`strip_initial_values`); with ``waves``,
    under the wrapper :data:`sim.waves.TOP`, which dumps its own level (the ports and the
    trace record's fields), or with ``waves_all`` every net of the core too. The build is
    kept (by its Verilog, simulator and waves) and reused. Returns the runner, the build
    folder, the build time in seconds (0 when reused) and what the testbench needs to know
    of the build (:data:`sim.cosim.DEBUG_ENV`)."""
    if simulator not in SIMULATORS:
        raise ParamError(f"simulator {simulator!r}: must be one of {', '.join(SIMULATORS)}")
    out = generate.build(params, TOPLEVEL)
    text = out.verilog
    if strip:
        text = strip_initial_values(text)
    if simulator == "icarus":
        text = icarus_compatible(text)
    waves = waves or waves_all
    files = {f"{TOPLEVEL}.v": text}
    if waves:
        files[f"{wavefiles.TOP}.v"] = wavefiles.wrapper_verilog(text, out.port_map, simulator,
                                                                 everything=waves_all)
        if simulator == "verilator":
            files["waves_dpi.cpp"] = wavefiles.VERILATOR_DPI
            if not waves_all:
                files["waves.vlt"] = wavefiles.verilator_control(f"{TOPLEVEL}.v")
    key = hashlib.sha256("".join(files.values()).encode()).hexdigest()[:12]
    quick = simulator == "verilator" and os.environ.get(QUICK_BUILD_ENV) == "1"
    tag = ("-waves-all" if waves_all else "-waves" if waves else "") + ("-quick" if quick else "")
    build_dir = Path(root, f"build-{simulator}-{key}{tag}").resolve()
    if simulator == "verilator":
        _use_verilator()
    runner = get_runner(simulator)
    stamp = build_dir / "built"
    t = time.perf_counter()
    with build_lock(build_dir):     # another process building the same waits, then reuses
        fresh = not stamp.exists()
        if fresh:
            _build(runner, simulator, build_dir, files, waves, quick)
    if waves:
        # beside the build, for the runs to copy; not part of it (it names the signals)
        write_atomic(str(build_dir / "waves.gtkw"), wavefiles.save_file(out.port_map))
    outputs = [p["name"] for p in out.port_map["ports"] if p["direction"] == "output"]
    debug = {"fsm": out.fsm_encoding, "outputs": outputs}
    return runner, build_dir, (time.perf_counter() - t) if fresh else 0.0, debug


def _build(runner, simulator, build_dir, files, waves, quick):
    """Write ``files`` into ``build_dir`` and build them there."""
    t = time.perf_counter()
    # a Verilator build takes a minute or two (Icarus's a second): say so
    slow = simulator == "verilator"
    if slow:
        print(f"building the core for Verilator in {build_dir} (a minute or two) ...",
              file=sys.stderr, flush=True)
    build_dir.mkdir(parents=True, exist_ok=True)
    for name, content in files.items():
        (build_dir / name).write_text(content)
    sources = [build_dir / name for name in files if name.endswith(".v")]
    sources += [VerilatorControlFile(build_dir / name) for name in files
                if name.endswith(".vlt")]
    build_args = []
    if simulator == "verilator":
        build_args = ["-Wno-fatal"] + ([] if quick else ["-O3"])
    if waves and simulator == "verilator":
        build_args += ["--trace-fst", str(build_dir / "waves_dpi.cpp"),
                       *wavefiles.verilator_lz4(build_dir)]
    env = dict(NO_COCOTB_WAVES)
    if quick:
        env["MAKEFLAGS"] = " ".join([os.environ.get("MAKEFLAGS", ""), *QUICK_MAKE_FLAGS]).strip()
    with _environ(**env):
        # Icarus: the wrapper dumps, not cocotb's dump module (which dumps every net)
        runner.build(sources=sources, hdl_toplevel=wavefiles.TOP if waves else TOPLEVEL,
                     build_dir=build_dir, build_args=build_args, timescale=("1ns", "1ps"),
                     waves=waves and simulator == "verilator", always=True,
                     log_file=build_dir / "build.log")
    (build_dir / "built").write_text("")
    if slow:
        print(f"built in {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)


def cosimulate(cfg, simulator=None, waves=False, root="build/sim", quiet=True, strip=False,
               wave_steps=None, waves_all=False):
    """Run ``cfg`` (a :class:`~sim.config.CosimConfig`) on ``simulator``; return the summary
    the testbench wrote, with the simulator and the build time added (a mismatch is in
    the summary). With ``quiet``, the simulator's output goes to ``sim.log`` only; with
    ``strip``, the core is built without initial values. ``waves``, ``wave_steps`` and
    ``waves_all`` are :func:`cosimulate_many`'s."""
    return cosimulate_many([cfg], simulator, waves, root, quiet, strip,
                           wave_steps=wave_steps, waves_all=waves_all)[0]


def cosimulate_many(configs, simulator=None, waves=False, root="build/sim", quiet=True,
                    strip=False, log_dir=None, wave_steps=None, waves_all=False,
                    prebuilt=None):
    """Run ``configs``, which share their parameters, one after another in one simulation
    of one build (each from a reset; each writes to its own ``out_dir``); return their
    summaries, as :func:`cosimulate`. The simulator's log goes to ``log_dir`` (by default
    the first configuration's ``out_dir``).

    With ``waves`` (or ``wave_steps`` or ``waves_all``) the first configuration's folder
    gets ``waves.fst`` (the wrapper's level: the ports and the trace record's fields, or
    with ``waves_all`` every net) and ``waves.gtkw`` (:func:`sim.waves.save_file`);
    ``wave_steps``, ``(first, last)``, dumps only those steps of the first configuration's
    run (:class:`sim.waves.Window`).

    ``prebuilt``, what :func:`build` returns, runs that build instead of the generated
    Verilog's (a gate-level netlist, :func:`sim.gate_level.build`; its ``gate_dump`` dumps
    the ``wave_steps`` window as VCD, which stays in the log folder)."""
    simulator = simulator or default_simulator()
    params = configs[0].make_params()
    if any(c.make_params() != params for c in configs):
        raise ParamError("configs run on one build must share their parameters")
    if prebuilt is not None:
        runner, build_dir, build_s, debug = prebuilt
        waves = waves_all = False
    else:
        waves = bool(waves or wave_steps or waves_all)
        runner, build_dir, build_s, debug = build(simulator, params, root, waves, strip,
                                                  waves_all)
    configs = [dataclasses.replace(c, out_dir=str(Path(c.out_dir).resolve()))
               for c in configs]
    paths = []
    for c in configs:
        Path(c.out_dir).mkdir(parents=True, exist_ok=True)
        path = Path(c.out_dir, "summary.json")
        # what an earlier run left here would pass for this run's
        for stale in STALE_OUTPUTS:
            Path(c.out_dir, stale).unlink(missing_ok=True)
        paths.append(path)
    out = Path(log_dir or configs[0].out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    env = {**CosimConfig.to_env(configs), DEBUG_ENV: json.dumps(debug),
           "RP_COSIM_SIMULATOR": simulator}
    if waves or (prebuilt is not None and debug.get("gate_dump")):
        env[wavefiles.WINDOW_ENV] = json.dumps(wave_steps and list(wave_steps))
    Path(out, wavefiles.DUMP_FILE).unlink(missing_ok=True)
    # a netlist's VCD: cocotb's runner gives vvp -none without waves; vvp takes the last
    dump_format = {"SIM_CMD_SUFFIX": "-vcd"} if prebuilt is not None \
        and debug.get("gate_dump") else {}
    try:
        with _environ(**NO_COCOTB_WAVES, **dump_format):
            # Icarus: cocotb's waves give vvp -fst; Verilator: the model dumps, not the
            # dump of cocotb's main (every signal traced, from the first clock)
            runner.test(test_module="sim.cosim",
                        hdl_toplevel=wavefiles.TOP if waves else TOPLEVEL,
                        hdl_toplevel_lang="verilog", build_dir=build_dir, test_dir=out,
                        extra_env=env, waves=waves and simulator == "icarus",
                        timescale=("1ns", "1ps"), results_xml=str(out / "results.xml"),
                        log_file=out / "sim.log" if quiet else None)
    except SystemExit:
        pass        # cocotb's runner ends a failed test so under pytest; the summaries say
    summaries = []
    for path in paths:
        if not path.exists():
            raise RuntimeError(f"the simulation wrote no {path}; see {out / 'sim.log'}")
        summaries.append(json.loads(path.read_text()))
    dump = out / wavefiles.DUMP_FILE
    if waves and dump.exists():
        target = out / "waves.fst"
        os.replace(dump, target)
        write_atomic(str(out / "waves.gtkw"),
                     wavefiles.with_view((build_dir / "waves.gtkw").read_text(), target))
        summaries[0]["waves"] = str(target)
    made_by = manifest(params, simulator=simulator)
    for path, summary in zip(paths, summaries):
        summary["simulator"] = simulator
        summary["build_s"] = round(build_s, 2)
        summary["manifest"] = made_by
        write_atomic(str(path), json.dumps(summary, indent=1) + "\n")
    return summaries
