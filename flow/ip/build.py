"""Writing the IP folder (``make ip``): the core's Verilog, port map and instance template,
the AXI4-Stream wrapper, the FuseSoC core file with its simulation files, the datasheet and
a manifest; and Verilator's lint of the wrapper with the core."""

import hashlib
import json
import os
import re
import subprocess
import tempfile

from eda.verilator import verilator_bin, verilator_env
from flow import generate
from flow.portmap import port_map_json
from model.output import manifest, project_version, write_atomic

from .axis import axis_ports, axis_wrapper
from .core_file import core_file, vlnv
from .datasheet import datasheet
from .testbench import golden_run, hex_lines, testbench

__all__ = ["SIM_RUN", "core_waivers", "lint_wrapper", "write_ip"]

#: The FuseSoC simulation target's run: the golden model's Fig. 3 configuration, shortened.
SIM_RUN = {"learner": "rp", "nc": 1000, "seed": 0}


def core_waivers(core_file_name):
    """The core's Verilator waivers (``flow/verilator.vlt``) limited to the core's file, so
    that the wrapper is linted with none."""
    with open(generate.WAIVERS, encoding="utf-8") as f:
        text = f.read()
    return re.sub(r"^(lint_off -rule \w+)[ \t]*$", rf'\1 -file "*{core_file_name}"', text,
                  flags=re.M)


def lint_wrapper(core_path, wrapper_path, top):
    """``verilator --lint-only -Wall`` on the wrapper with the core (the core's waivers on
    the core's file only); returns Verilator's exit code."""
    env = verilator_env()
    with tempfile.TemporaryDirectory() as tmp:
        waivers = os.path.join(tmp, "core.vlt")
        with open(waivers, "w", encoding="utf-8") as f:
            f.write(core_waivers(os.path.basename(core_path)))
        return subprocess.run([verilator_bin(env), "--lint-only", "-Wall", "--top-module", top,
                               waivers, os.path.abspath(core_path),
                               os.path.abspath(wrapper_path)], cwd=tmp, env=env,
                              capture_output=True, text=True).returncode


def _files(module):
    """The IP folder's files, relative to it."""
    return {
        "core": f"{module}.v", "ports": f"{module}.ports.json", "template": f"{module}_inst.v",
        "wrapper": f"{module}_axis.v", "core_file": f"{module}.core",
        "waivers": f"{module}.vlt", "core_icarus": f"sim/{module}_icarus.v",
        "testbench": f"sim/{module}_axis_tb.v", "core_testbench": f"sim/{module}_tb.v",
        "data": ["sim/obs.hex", "sim/action.hex", "sim/trace.hex"],
        "datasheet": "datasheet.md",
    }


def write_ip(out, params, command, steps=2000, summaries=None, module="learner_core"):
    """Write the IP folder ``out`` for ``params`` (the FuseSoC simulation a run of
    ``steps`` steps); ``summaries`` are the ``make synth`` and ``make asic`` summaries the
    datasheet takes its figures from (:func:`flow.ip.datasheet.datasheet`). Every file is
    written atomically; ``manifest.json``, last, lists them with their SHA-256. Returns the
    paths written."""
    built = generate.build(params, module, command=command)
    pmap = built.port_map
    files = _files(module)
    widths = {p["name"]: p["width"] for p in axis_ports(pmap)}
    obs, actions, records = golden_run(params, steps=steps, **SIM_RUN)
    version = project_version()
    texts = {
        "core": built.verilog, "ports": port_map_json(pmap), "template": built.template,
        "wrapper": axis_wrapper(pmap), "waivers": core_waivers(files["core"]),
        "core_icarus": generate.icarus_compatible(built.verilog),
        "testbench": testbench(pmap, params, SIM_RUN["learner"], SIM_RUN["seed"], steps,
                               name=f"{module}_axis"),
        "core_testbench": testbench(pmap, params, SIM_RUN["learner"], SIM_RUN["seed"], steps,
                                    bare=True),
        "sim/obs.hex": hex_lines(obs, widths["s_axis_obs_tdata"]),
        "sim/action.hex": hex_lines(actions, widths["m_axis_action_tdata"]),
        "sim/trace.hex": hex_lines(records, widths["m_axis_trace_tdata"]),
        "core_file": core_file(module, version, files,
                               "The module-based learning system of Ono, Sasaki and Iwata "
                               "(Q-learning, PPC, RP): the learner core and its AXI4-Stream "
                               "wrapper"),
        "datasheet": datasheet(params, pmap, built.verilog, summaries or {},
                               vlnv(module, version)),
    }
    written = {}
    for key, text in texts.items():
        rel = files.get(key, key)
        path = os.path.join(out, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        write_atomic(path, text)
        written[rel] = hashlib.sha256(text.encode()).hexdigest()
    made = manifest(params, command, vlnv=vlnv(module, version), sim_run={**SIM_RUN,
                                                                         "steps": steps},
                    summaries={k: v.get("path") for k, v in (summaries or {}).items()},
                    files=written)
    write_atomic(os.path.join(out, "manifest.json"), json.dumps(made, indent=1) + "\n")
    return [os.path.join(out, rel) for rel in written] + [os.path.join(out, "manifest.json")]
