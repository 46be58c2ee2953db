"""The proof tasks, their SymbiYosys files, the parallel runs and the summary.

A :class:`Task` names one property (a harness of :mod:`formal.harness`, a parameter set, a
mode and a depth). :func:`run_task` writes its RTLIL and its ``.sby`` file into its own
folder, runs ``yowasp-sby`` there (YoWASP tools see only their working directory) with the
shims of :mod:`eda.yowasp` first on ``PATH``, and reads the verdict back from SymbiYosys's
``status`` file and log. :func:`run` runs many tasks on local processes
(:mod:`concurrent.futures`), prints one line per finished task and writes
``summary.json`` atomically.
"""

import concurrent.futures
import dataclasses
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from eda import yowasp
from model.output import PACKAGE, project_version

from . import cone

__all__ = ["Task", "sby_text", "run_task", "run", "write_summary",
           "project_version", "parse_log"]

ENGINE = "smtbmc boolector"
STRUCTURAL = "yosys write_json + cone search (formal.cone)"


@dataclasses.dataclass(frozen=True)
class Task:
    """One property to check.

    ``kind`` is ``prove`` (k-induction: a base case and an induction step of ``depth``),
    ``bmc`` (bounded: every trace of ``depth`` clocks from reset) or ``cover`` (each cover
    statement reached within ``depth`` clocks); ``structural`` has Yosys write the design
    (``build`` gives a component, converted with its ports) as a flat JSON netlist and
    ``analyse(netlist_text)`` return the problems it finds (none: pass). ``expect`` is the
    status the task must end with (``fail`` for the deliberately broken variants).
    ``build`` makes the elaboratable (a picklable zero-argument callable, so that a task
    is cheap to list and runs in a worker process).
    """
    name: str
    kind: str
    depth: int
    build: object
    params: str = "small"
    what: str = ""
    expect: str = "pass"
    quick: bool = False
    analyse: object = None
    timeout: int = 600
    script: str = ""        # Yosys commands after ``prep`` (solver tasks)
    cost: float = 10        # rough seconds, to start the longest tasks first

    @property
    def engine(self):
        return STRUCTURAL if self.kind == "structural" else ENGINE


def sby_text(task, il_name="design.il"):
    """The ``.sby`` file of a solver task."""
    mode = {"prove": "prove", "bmc": "bmc", "cover": "cover"}[task.kind]
    return (f"[options]\nmode {mode}\ndepth {task.depth}\n"
            f"\n[engines]\n{ENGINE}\n"
            f"\n[script]\nread_rtlil {il_name}\nprep -top top\n"
            + (task.script.strip() + "\n" if task.script else "")
            + f"\n[files]\n{il_name}\n")


def _rtlil(elaboratable, structural=False):
    from amaranth.back import rtlil
    if structural:          # the design itself, with its ports
        return rtlil.convert(elaboratable, name="top", emit_src=False)
    return rtlil.convert(elaboratable, ports=[], platform="formal", emit_src=True)


def _run(cmd, folder, log_name, env, timeout):
    """Run ``cmd`` in ``folder``, output to ``log_name``; on a timeout stop it with SIGTERM
    (SymbiYosys then stops its engines), SIGKILL if it lingers. Returns the exit code, or
    ``None`` on a timeout."""
    with open(os.path.join(folder, log_name), "w", encoding="utf-8") as log:
        proc = subprocess.Popen(cmd, cwd=folder, env=env, stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            return proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            return None
        except BaseException:
            os.killpg(proc.pid, signal.SIGTERM)
            raise


def check_messages(il_text):
    """``{cell number: message}`` of the ``$check`` cells (assert, assume, cover) in RTLIL
    from Amaranth, whose messages SymbiYosys does not print (it names the cell,
    ``_witness_.check_<number>``, and the source line)."""
    top = re.search(r"^module \\top$(.*?)^end$", il_text, re.M | re.S)
    il_text = top.group(1) if top else il_text
    out = {}
    for mo in re.finditer(r'cell \$check \$(\d+)\n\s*parameter \\FORMAT "((?:[^"\\]|\\.)*)"',
                          il_text):
        out[int(mo.group(1))] = mo.group(2)
    return out


def _named(cell, messages):
    mo = re.fullmatch(r"(?:top\.)?_witness_\.check_(\d+)", cell)
    return messages.get(int(mo.group(1)), cell) if mo else cell


def parse_log(text, messages=None):
    """What SymbiYosys's log says: the failed assertions, the cover statements reached (with
    their step) and not reached, the counterexample traces; assertions and covers by their
    messages (``messages`` from :func:`check_messages`) where known."""
    messages = messages or {}
    failed = [_named(c, messages) for c in
              re.findall(r"failed assertion (\S+) at", text)]
    reached = [(_named(c, messages), int(step)) for c, step in
               re.findall(r"reached cover statement (\S+) at \S+ step (\d+)", text)]
    unreached = [_named(c, messages) for c in
                 re.findall(r"unreached cover statement (\S+)", text)]
    traces = re.findall(r"(?:counterexample|cover) trace(?: \[\w+\])?: (\S+)", text)
    steps = re.findall(r"Checking assertions in step (\d+)", text)
    return {"failed": sorted(set(failed)), "reached": reached,
            "unreached": sorted(set(unreached)), "traces": traces,
            "last_step": int(steps[-1]) if steps else None}


def run_task(task, out, env=None):
    """Run one task in ``out/<name>``; return its summary entry."""
    folder = os.path.join(out, task.name)
    if os.path.isdir(folder):
        shutil.rmtree(folder)
    os.makedirs(folder)
    t0 = time.monotonic()
    # a structural check is a proof (of a property of one clock, so depth 0) by another
    # method than a solver's
    entry = {"name": task.name, "property": task.what,
             "kind": "prove" if task.kind == "structural" else task.kind,
             "method": task.kind if task.kind == "structural" else "solver",
             "engine": task.engine, "depth": task.depth, "params": task.params,
             "expect": task.expect}
    try:
        structural = task.kind == "structural"
        il_text = _rtlil(task.build(), structural)
        with open(os.path.join(folder, "design.il"), "w", encoding="utf-8") as f:
            f.write(il_text)
        build_s = time.monotonic() - t0
        if structural:
            with open(os.path.join(folder, "netlist.ys"), "w", encoding="utf-8") as f:
                f.write(cone.SCRIPT)
            rc = _run([yowasp.require(("yosys",))["yosys"], "-q", "-s", "netlist.ys"],
                      folder, "yosys.log", env, task.timeout)
            if rc is None:
                status, details = "timeout", {}
            elif rc != 0:
                status, details = "error", {"error": f"yosys exited with {rc} (yosys.log)"}
            else:
                with open(os.path.join(folder, "netlist.json"), encoding="utf-8") as f:
                    problems = task.analyse(f.read())
                status = "fail" if problems else "pass"
                details = {"failed": problems}
        else:
            with open(os.path.join(folder, "check.sby"), "w", encoding="utf-8") as f:
                f.write(sby_text(task))
            rc = _run(yowasp.sby_command("-f", "-j", "1", "check.sby"), folder, "sby.log",
                      env, task.timeout)
            with open(os.path.join(folder, "sby.log"), encoding="utf-8",
                      errors="replace") as f:
                text = f.read()
            details = parse_log(text, check_messages(il_text))
            details["traces"] = [os.path.join(task.name, t) for t in details["traces"]]
            verdict = re.search(r"DONE \((\w+), rc=(\d+)\)", text)
            word = verdict.group(1) if verdict else ("TIMEOUT" if rc is None else "ERROR")
            status = {"PASS": "pass", "FAIL": "fail"}.get(word, word.lower())
            if rc is None:
                status = "timeout"
        entry.update(status=status, seconds=round(time.monotonic() - t0, 1),
                     build_seconds=round(build_s, 1),
                     **{k: v for k, v in details.items() if v not in (None, [])})
    except Exception as e:          # reported as the task's result; the run goes on
        entry.update(status="error", seconds=round(time.monotonic() - t0, 1), error=str(e))
    entry["ok"] = entry["status"] == task.expect
    return entry


def _run_one(args):
    task, out, env = args
    return run_task(task, out, env)


def run(tasks, out="build/formal", jobs=2, report=print, command=None, params=None):
    """Run ``tasks`` on ``jobs`` processes; print one line per finished task; write
    ``out/summary.json``; return the summary."""
    os.makedirs(out, exist_ok=True)
    shims = yowasp.shim_dir(os.path.join(os.path.abspath(out), "bin"))
    yowasp.warm_up(("yosys", "boolector"))
    env = yowasp.sby_env(shims)
    t0 = time.monotonic()
    entries = {}
    order = sorted(tasks, key=lambda t: -t.cost)        # the longest first
    with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(_run_one, (t, os.path.abspath(out), env)): t for t in order}
        for done, future in enumerate(concurrent.futures.as_completed(futures), 1):
            task = futures[future]
            entry = future.result()
            entries[task.name] = entry
            mark = "ok " if entry["ok"] else "BAD"
            extra = "" if task.expect == "pass" else f" (expected {task.expect})"
            report(f"[{done:>2}/{len(tasks)}] {mark} {entry['status']:<7}{extra} "
                   f"{task.name:<40} {task.kind:<10} depth {task.depth:<3} "
                   f"{entry['seconds']:>6.1f} s")
    wall = round(time.monotonic() - t0, 1)
    summary = {
        "command": command or " ".join([os.path.basename(sys.executable), "-m", "formal"]),
        "project": PACKAGE, "version": project_version(),
        "params": params or {},
        "jobs": jobs, "wall_seconds": wall,
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "ok": all(e["ok"] for e in entries.values()),
        "properties": [entries[t.name] for t in tasks],
    }
    write_summary(summary, os.path.join(out, "summary.json"))
    return summary


def write_summary(summary, path):
    """Write ``summary`` as JSON to ``path`` atomically (a temporary file, then
    :func:`os.replace`)."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)
