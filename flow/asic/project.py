"""The qflow project of one design, and its stages.

qflow keeps a project in one folder (``source/`` the Verilog, the netlists, the placement
and the layout beside it, ``log/`` its logs). Each stage here is one qflow process
(``qflow -T osu018 PROCESS TOP``, run in the folder) with the options of
``project_vars.sh`` and graywolf's ``TOP.par``, and leaves a done record,
``STAGE.done``: the stage's key (a hash of the previous stage's key, its own options and
the tools' versions; the first stage's of the Verilog itself) and its time. A stage whose
record holds the key it would have is not run again, so ``make asic`` after a change of the
router's options starts at the router, and after no change at all reads everything back.
"""

import hashlib
import json
import os
import re
import subprocess
import time
from pathlib import Path

from model.output import write_atomic

from .reports import LVS_FAILURE
from .tools import TECH, FlowError

__all__ = ["STAGES", "PlaceOptions", "TECH_VIA_STACK", "set_router_script", "write_project",
           "stage_key", "run_stage", "read_done", "found_drc_errors",
           "found_lvs_errors", "go_on_after_drc_errors"]

#: The qflow processes the flow runs, in order (static timing is OpenSTA's, run by
#: :mod:`flow.asic.timing`, between place and route and after route).
STAGES = ("synthesize", "place", "route", "migrate", "drc", "lvs", "gdsii")


#: qrouter's ``via stack`` as qflow's script for the OSU cells sets it: no via on another.
TECH_VIA_STACK = 1


class PlaceOptions:
    """graywolf's effort and seed, the cells' initial density, and qrouter's via stacking.

    Parameters
    ----------
    fast : int
        ``TWSC*fast`` in the ``.par``: graywolf's moves per temperature divided by this
        (1 is its default effort; 8 anneals 20,000 cells in about a quarter of an hour
        here, where the default takes hours).
    seed : int
        ``*random.seed``: placements vary with it.
    density : float or None
        qflow's ``initial_density``: fill cells added before placement so that the cells
        take this fraction of the rows (room for the router), or None for graywolf's own
        packing (about 90% of the rows, which qrouter did not finish on a 6,000-cell core
        in half an hour).
    via_stack : int
        qrouter's ``via stack``: how many vias it may stack at a point (qflow's script for
        these cells sets 1, :data:`TECH_VIA_STACK`; with 2 the router converges faster but
        magic's DRC fails the stacked vias); written into the router's script before
        routing.
    stage3 : bool
        Run qrouter's stage 3 once every net is routed (``standard_route``'s cleanup: each
        net ripped up and routed again, to shorten the wires). Off by default: on the
        paper-sized core it rerouted about 55 nets a minute, hours for its 22,000.
    """

    def __init__(self, fast=8, seed=12345, density=0.6, via_stack=TECH_VIA_STACK,
                 stage3=False):
        self.fast, self.seed, self.density = int(fast), int(seed), density
        self.via_stack, self.stage3 = int(via_stack), bool(stage3)

    def as_dict(self):
        """The placement's options (its stage's key)."""
        return {"fast": self.fast, "seed": self.seed, "density": self.density}

    def route_dict(self):
        """The routing's options (its stage's key): the placement's, whether stage 3 runs,
        and the via stacking where it is not qflow's."""
        extra = {} if self.via_stack == TECH_VIA_STACK else {"via_stack": self.via_stack}
        return {**self.as_dict(), "stage3": self.stage3, **extra}


def set_router_script(folder, top, options):
    """Set ``via stack`` and whether ``standard_route`` runs stage 3 (its third argument,
    ``nocleanup``) in the router's script (``TOP.cfg``, which the placement writes) from
    :class:`PlaceOptions` ``options``."""
    path = Path(folder, f"{top}.cfg")
    text = path.read_text()
    new, found = re.subn(r"^via stack \S+$", f"via stack {options.via_stack}", text,
                         flags=re.MULTILINE)
    if not found:
        raise FlowError(f"{path}: no 'via stack' line for the router")
    skip = "false" if options.stage3 else "true"
    new, found = re.subn(r"^(qrouter::standard_route \S+ \S+)( \S+)?$", rf"\1 {skip}", new,
                         flags=re.MULTILINE)
    if not found:
        raise FlowError(f"{path}: no 'qrouter::standard_route' line for the router")
    if new != text:
        write_atomic(str(path), new)


def _par_text(template, options):
    """graywolf's parameter file: the technology's, with the seed and the effort set."""
    lines = [ln for ln in template.splitlines() if not ln.startswith("TWSC*fast")]
    text = "\n".join(lines) + "\n"
    text = re.sub(r"^\*random\.seed\s*:.*$", f"*random.seed\t      : {options.seed}", text,
                  flags=re.MULTILINE)
    if options.fast > 1:
        text += f"TWSC*fast : {options.fast}\n"
    return text


def abc_script(delay_ps):
    """ABC's script for an area-oriented mapping onto the cells under a delay target of
    ``delay_ps`` (``&nf -D``), then buffering and sizing: the cells on late paths made
    stronger (``upsize``), the others weaker (``dnsize``). qflow's own script maps for delay
    (``map``) with no target and sizes nothing."""
    return "\n".join(["strash", "ifraig", "scorr", "dc2", "dretime", "strash", "&get -n",
                      "&dch -f", f"&nf -D {delay_ps}", "&put", "buffer -p",
                      f"upsize -D {delay_ps}", f"dnsize -D {delay_ps}"]) + "\n"


def write_project(folder, top, verilog, place, route_options="", abc_delay_ps=None):
    """The project's inputs in ``folder``: ``source/TOP.v``, ``project_vars.sh`` (the
    placement's density, qrouter's options, with ``abc_delay_ps`` ABC's area-oriented
    script under a delay target, :func:`abc_script`) and ``TOP.par`` (graywolf's effort and
    seed). Files whose content is unchanged are left as they are (qflow compares times)."""
    folder = Path(folder)
    (folder / "source").mkdir(parents=True, exist_ok=True)
    (folder / "log").mkdir(exist_ok=True)
    lines = ["#!/usr/bin/tcsh -f", "# written by flow.asic: the options of this project"]
    if abc_delay_ps is not None:
        write_atomic(str(folder / "abc_timing.script"), abc_script(abc_delay_ps))
        lines.append(f"set abc_script = {folder / 'abc_timing.script'}")
    if place.density is not None:
        lines.append(f"set initial_density = {place.density}")
    if route_options:
        lines.append(f'set qrouter_options = "{route_options}"')
    files = {folder / "source" / f"{top}.v": verilog,
             folder / "project_vars.sh": "\n".join(lines) + "\n",
             folder / f"{top}.par": _par_text((TECH / "osu018.par").read_text(), place)}
    for path, text in files.items():
        if not path.exists() or path.read_text() != text:
            write_atomic(str(path), text)


#: How often a running stage's progress is said (seconds).
PROGRESS_S = 60


def progress_line(log_path):
    """The last line of a stage's tool log that says how far it is (qrouter's nets
    remaining or failed, graywolf's attempts), or its last line; None without a log."""
    try:
        with open(log_path, "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().decode(errors="replace").splitlines()
    except OSError:
        return None
    lines = [l.strip() for l in lines if l.strip()]
    if not lines:
        return None
    telling = [l for l in lines if re.match(r"(Nets remaining|Failed net routes|\*\*\* Running|"
                                            r"tracks = )", l)]
    return (telling or lines)[-1][:120]


def stage_key(previous, stage, options, versions):
    """A stage's key: what its outputs are made from."""
    blob = json.dumps([previous, stage, options, versions], sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def read_done(folder, stage):
    """The stage's done record, or None."""
    path = Path(folder, f"{stage}.done")
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def found_drc_errors(text):
    """qflow's DRC stage's line when magic found errors (``DRC failure: There are N DRC
    errors in the layout.``), else None."""
    m = re.search(r"DRC failure:\s+There (?:are|is) \d+ DRC errors? in the layout\.", text)
    return m.group(0) if m else None


def found_lvs_errors(text):
    """qflow's LVS stage's line when netgen found the netlists different (``Design fails
    LVS with N errors.``), else None."""
    m = re.search(LVS_FAILURE, text)
    return m.group(0) if m else None


def go_on_after_drc_errors(folder):
    """Let qflow's GDS stage run after a DRC that found errors: it refuses while the DRC
    log's last line says "error condition", so a line saying the flow counted them goes
    after it."""
    path = Path(folder, "log", "drc.log")
    if path.exists() and "error condition" in (path.read_text().strip().splitlines()
                                               or [""])[-1]:
        with open(path, "a") as f:
            f.write("The DRC errors are counted in the flow's summary (drc_errors); "
                    "the flow goes on.\n")


def run_stage(folder, top, stage, key, progress=print):
    """Run qflow's ``stage`` in ``folder`` unless its done record holds ``key``. Returns
    ``(seconds, reused)``: the stage's time (the recorded one when reused). qflow's own
    output goes to ``log/STAGE.out``; a stage that fails raises :class:`FlowError` naming
    its log (a DRC that finds errors or an LVS that finds a mismatch has not failed: the
    summary counts them)."""
    done = read_done(folder, stage)
    if done is not None and done.get("key") == key:
        return done["seconds"], True
    Path(folder, f"{stage}.done").unlink(missing_ok=True)
    progress(f"  {stage} ...")
    log = Path(folder, "log", f"{stage}.out")
    t = time.perf_counter()
    with open(log, "w") as out:
        # without a display: graywolf then runs without graphics (qflow gives it -n)
        env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
        proc = subprocess.Popen(["qflow", "-T", "osu018", stage, top], cwd=folder,
                                stdout=out, stderr=subprocess.STDOUT, env=env)
        said = None
        while True:
            try:
                rc = proc.wait(timeout=PROGRESS_S)
                break
            except subprocess.TimeoutExpired:
                line = progress_line(Path(folder, "log", f"{stage}.log"))
                if line and line != said:
                    progress(f"  {stage}, {(time.perf_counter() - t) / 60:.0f} min: {line}")
                    said = line
    seconds = time.perf_counter() - t
    text = log.read_text(errors="replace")
    found = {"drc": found_drc_errors, "lvs": found_lvs_errors}.get(stage, lambda t: None)(text)
    if found:
        # qflow stops on DRC errors and on an LVS mismatch; the flow goes on, its summary
        # counts them and its exit status says so
        progress(f"  {stage}: {found} (see {folder}/log/{stage}.log)")
    elif rc != 0 or "Premature exit" in text or "flow stopped on error" in text:
        tail = "\n".join(text.splitlines()[-5:])
        raise FlowError(f"qflow {stage} failed (exit {rc}); see {log}:\n{tail}")
    write_atomic(str(Path(folder, f"{stage}.done")),
                 json.dumps({"key": key, "seconds": round(seconds, 1)}) + "\n")
    return seconds, False
