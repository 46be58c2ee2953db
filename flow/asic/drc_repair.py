"""Repairing the routed layout's DRC errors: qrouter leaves a few (a metal pad under the
minimum area where a route jogs into a via, a spacing error between two nets' wires), and
magic finds them. A round of the repair lists magic's error boxes on the routed DEF (read
as qflow's migrate reads it, without migrate's extraction: a minute, not ten to twenty, on
the paper-sized core), names the nets whose wires reach each box (:mod:`.def_routes`), rips
those nets up in qrouter with every other route kept, routes them again, writes the layout
back (DEF and RC) and lists the errors again. Rounds go on while errors are left and each
round removes some, at most :data:`ROUNDS` of them; qflow's migrate and DRC stages then
check the layout the repair left.
"""

import re
import shutil
import subprocess
from pathlib import Path

from model.output import write_atomic

from .def_routes import net_shapes, nets_near, replace_nets, without_wiring
from .tools import TECH, FlowError

__all__ = ["ROUNDS", "HALO_UM", "drc_listing_script", "parse_drc_listing", "error_layers",
           "nets_at_errors", "small_pad_obstructions", "reroute_script", "list_drc_errors",
           "reroute", "replace_rc_lines", "repair"]

#: The most rounds of rip-up and reroute.
ROUNDS = 3
#: How far from an error box a net's wire may end and still be taken as part of the error:
#: the metal spacing rule of these layers (0.3 um).
HALO_UM = 0.3

LEF = TECH / "osu018_stdcells.lef"


def drc_listing_script(top, lef=LEF):
    """magic's script that reads the routed ``TOP.def`` as qflow's migrate stage does, checks
    it as qflow's DRC stage checks the migrated layout, and prints each error as
    ``drc-error {RULE} X1 Y1 X2 Y2`` (magic's internal units) and the units' size as
    ``drc-units UM``."""
    return "\n".join([
        "box 0 0 0 0", "drc off", "snap int", f"lef read {lef}", f"def read {top}",
        f"load {top}", "drc on", "select top cell", "expand",
        "drc check", "drc catchup",
        'puts stdout "drc-count [drc list count total]"',
        'puts stdout "drc-units [cif scale out]"',
        "foreach {why boxes} [drc listall why] {",
        '    foreach b $boxes { puts stdout "drc-error {$why} $b" }', "}",
        "quit -noprompt"]) + "\n"


def parse_drc_listing(text):
    """``(count, errors)`` of :func:`drc_listing_script`'s output: magic's count and each
    error as ``(rule, (x1, y1, x2, y2))`` in um."""
    count = re.search(r"^drc-count (\d+)\s*$", text, re.MULTILINE)
    units = re.search(r"^drc-units ([\d.eE+-]+)\s*$", text, re.MULTILINE)
    if not count or not units:
        raise FlowError("magic's DRC listing holds no error count or units")
    um = float(units.group(1))
    errors = []
    for m in re.finditer(r"^drc-error \{(.*)\} (-?\d+) (-?\d+) (-?\d+) (-?\d+)\s*$", text,
                         re.MULTILINE):
        box = tuple(round(int(v) * um, 4) for v in m.group(2, 3, 4, 5))
        errors.append((m.group(1), box))
    return int(count.group(1)), errors


def error_layers(rule):
    """The routing layers magic's rule text names (``Metal2 area < 20``: metal2; a via
    rule: the two metals it joins); empty when it names none (then every layer counts)."""
    layers = {f"metal{n}" for n in re.findall(r"\bMetal(\d)", rule, re.IGNORECASE)}
    for n in re.findall(r"\bVia(\d?)\b", rule, re.IGNORECASE):
        low = int(n or 1)
        layers |= {f"metal{low}", f"metal{low + 1}"}
    return layers


def nets_at_errors(errors, def_text, halo=HALO_UM):
    """``[(rule, box, nets)]``: the signal nets whose routed wires reach each error box;
    an error no signal net reaches (in a cell, on a power rail) has no nets."""
    shapes = net_shapes(def_text)
    return [(rule, box, nets_near(shapes, error_layers(rule), box, halo))
            for rule, box in errors]


#: The routing layers of the OSU 0.18 um cells' LEF.
METALS = 6


def small_pad_obstructions(errors, halo=HALO_UM):
    """qrouter obstructions ``(x1, y1, x2, y2, layer)`` (um) that keep a rerouted net's
    vias off each metal pad under the minimum area (magic's ``MetalN area`` errors): the
    metals above and below it over the error's box and ``halo``, so that the route leaves
    the spot on the pad's own layer and the pad grows into a wire. (Routed again without
    them, a net whose pin is such a pad, a via up at the pin, comes back the same.)"""
    found = set()
    for rule, (x1, y1, x2, y2) in errors:
        m = re.match(r"Metal(\d) area\b", rule, re.IGNORECASE)
        if m:
            n = int(m.group(1))
            found |= {(round(x1 - halo, 4), round(y1 - halo, 4), round(x2 + halo, 4),
                       round(y2 + halo, 4), f"metal{k}")
                      for k in (n - 1, n + 1) if 1 <= k <= METALS}
    return sorted(found)


def _settings(cfg_text):
    """The router script's settings: its lines before it reads the design."""
    lines = []
    for line in cfg_text.splitlines():
        if line.startswith("read_def"):
            return lines
        lines.append(line)
    raise FlowError("the router's script has no read_def line")


def reroute_script(cfg_text, def_in, nets, def_out, rc_out, obstructions=()):
    """qrouter's script that reads ``def_in`` (the routed layout with ``nets``' wiring
    taken out) with the router's settings (its ``cfg_text``) and ``obstructions``
    (:func:`small_pad_obstructions`), routes each of ``nets`` around every other route
    (the ones that cannot are routed with rip-up of what they collide with, as qrouter's
    stage 2 does), and writes ``def_out`` and the RC ``rc_out``. It prints
    ``reroute-failing N``."""
    names = " ".join("{" + n + "}" for n in nets)
    blocked = [f"obstruction {x1:g} {y1:g} {x2:g} {y2:g} {layer}"
               for x1, y1, x2, y2, layer in obstructions]
    return "\n".join(_settings(cfg_text) + blocked + [
        f"read_def {def_in}",
        f"foreach n [list {names}] {{ stage1 route $n }}",
        "set left [llength [failing]]",
        "for {set i 0} {$left > 0 && $i < 5} {incr i} { set left [stage2 mask none] }",
        f"cleanup net {names}",
        'puts stdout "reroute-failing $left"',
        f"write_def {def_out}",
        f"write_delays {rc_out}",
        "quit"]) + "\n"


def list_drc_errors(folder, top):
    """magic's DRC errors of the routed ``TOP.def`` in ``folder``: ``(count, errors)`` as
    :func:`parse_drc_listing` gives them; magic's output goes to ``log/drc_listing.log``."""
    script = Path(folder, "drc_listing.tcl")
    script.write_text(drc_listing_script(top))
    run = subprocess.run(["magic", "-dnull", "-noconsole", script.name], cwd=folder,
                         capture_output=True, text=True, stdin=subprocess.DEVNULL)
    Path(folder, "log", "drc_listing.log").write_text(run.stdout + run.stderr)
    if run.returncode != 0:
        raise FlowError(f"magic's DRC listing failed (exit {run.returncode}); see "
                        f"{folder}/log/drc_listing.log")
    return parse_drc_listing(run.stdout)


def reroute(folder, top, nets, round_no, obstructions=()):
    """Reroute ``nets`` of the routed ``TOP.def`` (qrouter, with the router's settings from
    ``TOP.cfg``): their wiring taken out (``TOP_repairN_in.def``), routed again around
    every other net's, and put back into ``TOP.def``'s text with every other net's left as
    it was (:func:`.def_routes.replace_nets`); their RC lines likewise into ``TOP.rc``.
    Returns the number of nets qrouter could not route (its output in
    ``log/repairN.log``); the layout is changed only when that is 0."""
    folder = Path(folder)
    routed, rc = folder / f"{top}.def", folder / f"{top}.rc"
    def_in = f"{top}_repair{round_no}_in.def"
    def_out, rc_out = f"{top}_repair{round_no}.def", f"{top}_repair{round_no}.rc"
    (folder / def_in).write_text(without_wiring(routed.read_text(), nets))
    script = folder / f"repair{round_no}.cfg"
    script.write_text(reroute_script((folder / f"{top}.cfg").read_text(), def_in, nets,
                                     def_out, rc_out, obstructions))
    run = subprocess.run(["qrouter", "-noc", "-nog", "-s", script.name], cwd=folder,
                         capture_output=True, text=True, stdin=subprocess.DEVNULL)
    log = folder / "log" / f"repair{round_no}.log"
    log.write_text(run.stdout + run.stderr)
    left = re.search(r"^reroute-failing (\d+)\s*$", run.stdout, re.MULTILINE)
    if run.returncode != 0 or not left or not (folder / def_out).exists():
        raise FlowError(f"qrouter's reroute failed (exit {run.returncode}); see {log}")
    if int(left.group(1)) == 0:
        write_atomic(str(routed), replace_nets(routed.read_text(),
                                               (folder / def_out).read_text(), nets))
        write_atomic(str(rc), replace_rc_lines(rc.read_text(),
                                               (folder / rc_out).read_text(), nets))
    return int(left.group(1))


def replace_rc_lines(rc_text, other_text, nets):
    """qrouter's RC file (a line a net, its name first) with the lines of ``nets`` taken
    from ``other_text``."""
    theirs = {l.split()[0]: l for l in other_text.splitlines() if l.split()}
    missing = [n for n in nets if n not in theirs]
    if missing:
        raise FlowError(f"qrouter's reroute wrote no RC line for net {missing[0]}")
    return "".join((theirs[l.split()[0]] if l.split() and l.split()[0] in nets else l) + "\n"
                   for l in rc_text.splitlines())


def repair(folder, top, progress=print, rounds=ROUNDS):
    """Rounds of rerouting the nets at magic's DRC errors of the routed ``TOP.def``, each
    followed by magic's check again, while errors are left, some net reaches them and the
    round before removed some. A round that leaves as many errors as it found or more is
    undone. Returns the record: the errors before, and each round's errors, rules, nets
    and outcome."""
    folder = Path(folder)
    count, errors = list_drc_errors(folder, top)
    record = {"errors_before": count, "rounds": []}
    for r in range(1, rounds + 1):
        if count == 0:
            break
        found = nets_at_errors(errors, (folder / f"{top}.def").read_text())
        nets = sorted({n for _, _, near in found for n in near})
        blocked = small_pad_obstructions(errors)
        entry = {"round": r, "errors": count, "rules": sorted({rule for rule, _ in errors}),
                 "nets": nets, "obstructions": len(blocked)}
        record["rounds"].append(entry)
        if not nets:
            entry["outcome"] = "no signal net reaches the errors"
            break
        progress(f"  drc repair, round {r}: {count} errors, rerouting {len(nets)} nets")
        for suffix in ("def", "rc"):
            shutil.copyfile(folder / f"{top}.{suffix}",
                            folder / f"{top}_repair{r}_before.{suffix}")
        left = reroute(folder, top, nets, r, blocked)
        if left:
            entry["outcome"] = f"qrouter could not route {left} of the nets; layout kept"
            break
        after, errors = list_drc_errors(folder, top)
        entry["errors_after"] = after
        if after >= count:
            for suffix in ("def", "rc"):
                shutil.copyfile(folder / f"{top}_repair{r}_before.{suffix}",
                                folder / f"{top}.{suffix}")
            entry["outcome"] = "no fewer errors; undone"
            break
        entry["outcome"] = "rerouted"
        count = after
    record["errors_after"] = count
    return record
