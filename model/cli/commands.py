"""The commands of ``python -m model`` (:mod:`model.cli.parser` parses their options): one
``cmd_NAME(args)`` each, taking the parsed arguments, printing its summary and writing its
files."""

import json
import math
import os
import sys
import time

from model.maze import load_mazes
from model.output import check_writable, manifest, write_atomic
from model.params import READINGS
from model.studies import experiments
from model.studies.sweep import engine_run
from model.trace import write_trace
from model.world import world_params

__all__ = ["SHORT", "cmd_run", "cmd_fig3", "cmd_fig4", "cmd_figures", "cmd_memory",
           "cmd_sensitivity", "cmd_detection", "cmd_mmrl", "cmd_claims", "cmd_study",
           "cmd_mazes_study"]


def _params(args):
    """The parameters of a command: ``--set`` overrides and, with ``--mazes``, the grid
    size of the maze file (a ``--set rows=``/``cols=`` that disagrees is refused). Without
    ``--mazes`` the world's six mazes are 5x5, so a command with a world refuses another
    grid (:func:`model.world.check_mazes`)."""
    p, mazes = world_params(args.set or [], getattr(args, "mazes", None),
                            world=hasattr(args, "mazes"))
    args._mazes = mazes
    return p


def _mazes(args):
    """The mazes of ``--mazes`` (read once per command), or ``None`` for the six."""
    if not getattr(args, "mazes", None):
        return None
    if getattr(args, "_mazes", None) is None:
        args._mazes = load_mazes(args.mazes)
    return args._mazes


def _write_json(path, data, params, args, quiet=False):
    """Write ``data`` with a manifest of what made it (the parameters, the ``--set``
    overrides, the maze file, the command, version, commit and tools), at once; say so
    unless ``quiet``."""
    check_writable(path)
    data = {**data, "manifest": manifest(params, overrides=list(args.set or []),
                                         mazes=getattr(args, "mazes", None))}
    write_atomic(path, json.dumps(data, indent=1) + "\n")
    if not quiet:
        print(f"wrote {path}")


def _memory_markdown(params, rps):
    table = experiments.memory_table(params, rps)
    totals = experiments.memory_totals(table)
    lines = ["| learner | structure | words | bits/word | bits |", "|---|---|---:|---:|---:|"]
    for k, rows in table.items():
        for name, words, bits in rows:
            lines.append(f"| {k} | {name} | {words} | {bits} | {words * bits} |")
    lines += ["", "| learner | data words (learned tables) | bits held |", "|---|---:|---:|"]
    for k, t in totals.items():
        lines.append(f"| {k} | {t['data_words']} | {t['bits']} |")
    if "rp" in totals and "mmrl" in totals:
        rp, mm = totals["rp"], totals["mmrl"]
        pred = next(w for name, w, _ in table["mmrl"] if name == "transition predictors")
        lines += ["", f"RP system / MMRL: data words {rp['data_words']} / {mm['data_words']} "
                  f"= 1/{mm['data_words'] / rp['data_words']:.0f} (MMRL's predictors "
                  f"alone, the paper's count: {rp['data_words']} / {pred} = "
                  f"1/{pred / rp['data_words']:.0f}); bits {rp['bits']} / {mm['bits']} = "
                  f"1/{mm['bits'] / rp['bits']:.0f}."]
    return "\n".join(lines) + "\n"


#: Short names of the learners in printed tables.
SHORT = {"q": "Q-learning", "ppc": "PPC", "rp": "RP system", "mmrl": "MMRL"}


class _Phase:
    """A long phase of a command on standard error: ``what ...`` when it starts, the time
    it took when it ends (``fig3: 4 runs (...) ... 4.1 s``)."""

    def __init__(self, what):
        self.what = what

    def __enter__(self):
        sys.stderr.write(f"{self.what} ... ")
        sys.stderr.flush()
        self.start = time.monotonic()
        return self

    def __exit__(self, kind, *_):
        sys.stderr.write(f"{time.monotonic() - self.start:.1f} s\n" if kind is None
                         else "failed\n")
        sys.stderr.flush()


def _table(header, rows):
    """Lines of a table: ``header`` and each row's cells right-aligned in columns as wide
    as their widest cell, the first column left-aligned."""
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]
    return ["  ".join(f"{c:<{w}}" if i == 0 else f"{c:>{w}}"
                      for i, (c, w) in enumerate(zip(r, widths))).rstrip()
            for r in [header] + rows]


def _fig4_table(data):
    """Fig. 4 as printed lines, one row per Nc: each learner's mean total reward and 95%
    interval, the oracle's reward and the RPs built (mean and 95% interval)."""
    learners = data["learners"]
    header = ["Nc"] + [SHORT.get(l, l) + (f" ({v['mode']})" if v["mode"] != data["mode"]
                                          else "") for l, v in learners.items()] + ["oracle"]
    built = [l for l, v in learners.items() if any(v["rps"])]
    header += [f"RPs built ({SHORT.get(l, l)})" for l in built]
    rows = []
    for i, nc in enumerate(data["nc"]):
        row = [str(nc)] + [f"{v['mean'][i]:.0f} ± {v['ci95'][i]:.0f}" for v in learners.values()]
        row.append(f"{data['oracle'][i]:.0f}")
        row += [f"{learners[l]['rps'][i]:.2f} ± {learners[l]['rps_ci95'][i]:.2f}" for l in built]
        rows.append(row)
    return [f"Fig. 4: total reward in {data['steps']} steps, mean ± 95% interval over "
            f"{data['seeds']} seeds ({data['mode']} mode)"] + _table(header, rows)


def _memory_summary(params, rps):
    """The memory table's totals as printed lines: data words and bits per learner."""
    totals = experiments.memory_totals(experiments.memory_table(params, rps))
    used = ", ".join(f"{n} RP{'s' if n != 1 else ''} counted as used by {SHORT.get(k, k)}"
                     for k, n in rps.items())
    return [f"Memory ({used}):"] + _table(
        ["", *(SHORT.get(k, k) for k in totals)],
        [["data words", *(str(t["data_words"]) for t in totals.values())],
         ["bits held", *(str(t["bits"]) for t in totals.values())]])


def cmd_run(args):
    p = _params(args)
    mazes = _mazes(args)
    if args.trace:
        check_writable(args.trace)
    r = engine_run(args.learner, args.nc, args.seed, args.steps, args.mode, p, mazes,
                   trace=bool(args.trace))
    if args.trace:
        write_trace(args.trace, r.records)
        print(f"wrote {args.trace} ({len(r.records)} records)", file=sys.stderr)
    s = r.summary()
    s["oracle_reward"] = experiments.oracle_reward(args.nc, args.seed, args.steps, p, mazes)
    print(json.dumps(s, indent=1))


def _fig3(args, files):
    """Fig. 3 with its phases on standard error; the files written are added to ``files``."""
    from model.studies.plots import plot_fig3
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()     # refused before a phase line is begun: the error is one line
    check_writable(args.out, folder=True)
    learners = experiments.ALL_LEARNERS
    with _Phase(f"fig3: {len(learners)} runs ({', '.join(learners)}; Nc = {args.nc}, "
                f"seed {args.seed}, {args.steps} steps, {args.mode})"):
        data = experiments.fig3(args.nc, args.seed, args.steps, args.mode, p,
                                mazes=_mazes(args))
    return _write_figure("fig3", plot_fig3, data, p, args, files)


def _fig4(args, files):
    """Fig. 4 with its progress on standard error; the files written are added to ``files``."""
    from model.studies.plots import plot_fig4
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.fig4(seeds=args.seeds, steps=args.steps, mode=args.mode, params=p,
                            workers=args.workers, mazes=_mazes(args), progress="fig4")
    return _write_figure("fig4", plot_fig4, data, p, args, files)


def _write_figure(name, plot, data, p, args, files):
    """``name``.json and ``name``.png in ``args.out``, added to ``files``; returns ``data``."""
    with _Phase(f"{name}: plot and data"):
        _write_json(os.path.join(args.out, f"{name}.json"), data, p, args, quiet=True)
        plot(data, os.path.join(args.out, f"{name}.png"))
    files += [f"{name}.png", f"{name}.json"]
    return data


def _wrote(folder, files):
    print(f"wrote {', '.join(files)} in {folder}")


def cmd_fig3(args):
    files = []
    data = _fig3(args, files)
    for l, v in data["learners"].items():
        counts = {k: n for k, n in v["events"].items() if n}
        print(f"{SHORT.get(l, l):10s} total reward {v['total_reward']:5d}"
              + (f", RPs built {v['rps_built']}" if l == "rp" else "")
              + (", events: " + ", ".join(f"{k} {n}" for k, n in counts.items())
                 if counts else ""))
    _wrote(args.out, files)


def cmd_fig4(args):
    files = []
    data = _fig4(args, files)
    print("\n".join(_fig4_table(data)))
    _wrote(args.out, files)


def cmd_memory(args, rps=None, quiet=False):
    text = _memory_markdown(_params(args), rps)
    path = os.path.join(args.out, "memory.md") if args.out else None
    if path:
        check_writable(path)
    if not quiet:
        print(text)
    if path:
        write_atomic(path, text)
        if not quiet:
            print(f"wrote {path}")
    return text


def cmd_sensitivity(args):
    from model.studies.plots import plot_sensitivity
    p = _params(args)
    check_writable(args.out, folder=True)
    data = experiments.sensitivity(seeds=args.seeds, mode=args.mode, params=p,
                                   workers=args.workers, mazes=_mazes(args))
    plot_sensitivity(data, os.path.join(args.out, "sensitivity.png"))
    print(f"RP system, mean ± 95% interval over {data['seeds']} seeds ({args.mode} mode)")
    first = 24
    print(f"{'Nc':<{first}}" + "".join(f"{nc:>12}" for nc in data["nc"]))
    q = data["q"]
    print(f"{'Q-learning (reference)':<{first}}"
          + "".join(f"{f'{m:.0f} ± {c:.0f}':>12}" for m, c in zip(q["mean"], q["ci95"])))
    for name, by in data["sweeps"].items():
        symbol = data["symbols"].get(name, name)
        for v, r in by.items():
            mark = " (default)" if str(v) == str(data["defaults"][name]) else ""
            print(f"{f'{symbol} = {v}{mark}':<{first}}" + "".join(
                f"{f'{m:.0f} ± {c:.0f}':>12}" for m, c in zip(r["rp"], r["ci95"]["rp"])))
    data["sweeps"] = {k: {str(v): r for v, r in by.items()} for k, by in data["sweeps"].items()}
    _write_json(os.path.join(args.out, "sensitivity.json"), data, p, args, quiet=True)
    _wrote(args.out, ["sensitivity.png", "sensitivity.json"])


def cmd_detection(args):
    data = experiments.detection_cost(args.nc, args.seeds, args.steps, args.mode,
                                      _params(args), _mazes(args))
    print(json.dumps(data, indent=1))


def cmd_mmrl(args):
    p = _params(args)
    mazes = _mazes(args)
    check_writable(args.out, folder=True)
    data = {"modules": experiments.mmrl_modules(seeds=args.seeds, params=p,
                                                workers=args.workers, mazes=mazes),
            "sensitivity": experiments.mmrl_sensitivity(seeds=args.seeds, params=p,
                                                        workers=args.workers, mazes=mazes)}
    sens = data["sensitivity"]
    sens["sweeps"] = {k: {str(v): r for v, r in by.items()} for k, by in sens["sweeps"].items()}
    _write_json(os.path.join(args.out, "mmrl.json"), data, p, args)
    m = data["modules"]
    print("Nc                     " + " ".join(f"{nc:7d}" for nc in m["nc"]))
    print("MMRL reward            " + " ".join(f"{v:7.1f}" for v in m["reward"]))
    print("Q-learning (float)     " + " ".join(f"{v:7.1f}" for v in sens["q"]))
    print("distinct owners        " + " ".join(f"{v:7.2f}" for v in m["distinct_owners"]))
    print("mazes met              " + " ".join(f"{v:7.2f}" for v in m["mazes_met"]))
    print("owner responsibility   " + " ".join(f"{v:7.2f}" for v in m["owner_responsibility"]))
    for name, by in sens["sweeps"].items():
        for v, r in by.items():
            print(f"{name + '=' + v:23s}" + " ".join(f"{x:7.1f}" for x in r))


def cmd_claims(args):
    from model.studies import claims
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()
    md, js = (os.path.join(args.out, name) for name in ("claims.md", "claims.json"))
    for path in (md, js):
        check_writable(path)
    source = os.path.join(args.source, "fig4.json") if args.source else None
    data = claims.claims(args.seeds, args.steps, args.mode, p, args.nc, args.fig3_nc,
                         args.workers, "claims", _mazes(args), source, args.mazes)
    _write_json(js, data, p, args, quiet=True)
    made = manifest(p, overrides=list(args.set or []), mazes=args.mazes)
    write_atomic(md, claims.markdown(data, made))
    print(f"The paper's claims ({data['seeds']} seeds, {data['steps']} steps, {args.mode}):")
    for c in data["claims"]:
        print(f"{c['id']:<3} {c['verdict']:<16} {c['claim']}\n{'':21}{c['measured']}")
    _wrote(args.out, ["claims.md", "claims.json"])


def cmd_study(args):
    from model.studies import study
    from model.studies.plots import plot_study
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()
    names = ("reconstruction.md", "reconstruction.json", "reconstruction.png")
    md, js, png = (os.path.join(args.out, name) for name in names)
    for path in (md, js, png):
        check_writable(path)
    choices = None if args.choices is None else {n: READINGS[n] for n in args.choices}
    data = study.study(args.seeds, args.steps, args.mode, p, args.nc, args.fig3_nc,
                       args.workers, True, _mazes(args), choices)
    _write_json(js, data, p, args, quiet=True)
    write_atomic(md, study.markdown(data, manifest(p, overrides=list(args.set or []),
                                                   mazes=args.mazes)))
    plot_study(data, png)
    print(f"The paper's open choices ({len(data['combinations'])} combinations, "
          f"{data['seeds']} seeds, {data['steps']} steps, {args.mode}):")
    for cid, hits in data["reproduces"].items():
        print(f"  claim {cid:<3} holds under {len(hits)} of {len(data['combinations'])}")
    spread = data["main_effects"]["spread"]
    print("  spread of RP - Q by choice: " + ", ".join(
        f"{n} {s:.0f}" for n, s in sorted(spread.items(), key=lambda x: -x[1])))
    _wrote(args.out, list(names))


def cmd_mazes_study(args):
    from model.mazeset import generate, write_set
    from model.studies import mazes_report, mazes_study
    from model.studies.mazes_plots import plot_mazes_study
    p = _params(args)
    if args.mode == "fixed":
        p.check_fixed()
    names = ("mazes_study.md", "mazes_study.json", "mazes_effects.png", "mazes_spread.png")
    md, js, effects, spread = (os.path.join(args.out, name) for name in names)
    for path in (md, js, effects, spread):
        check_writable(path)
    check_writable(os.path.join(args.out, "holding"), folder=True)
    data = mazes_study.mazes_study(args.sets, args.seeds, args.steps, args.mode, p, args.nc,
                                   args.fig3_nc, args.workers, True, args.first_set,
                                   args.engine)
    for seed in data["holding"]:
        write_set(os.path.join(args.out, "holding", f"set-{seed:05d}.txt"), generate(seed),
                  ["every claim of the paper holds under this set"])
    _write_json(js, data, p, args, quiet=True)
    write_atomic(md, mazes_report.markdown(data, manifest(p, overrides=list(args.set or []))))
    plot_mazes_study(data, effects, spread)
    print(f"The paper's claims under {data['n_sets']} maze sets ({data['seeds']} seeds, "
          f"{data['steps']} steps, {args.mode}): sets where each holds")
    for cid, counts in data["verdicts"].items():
        print(f"  claim {cid:<3} holds under {counts['holds']:>5}, refuted under "
              f"{counts['refuted']:>5}; model/mazes.txt: {data['reference']['claims'][cid]}")
    print(f"  every claim holds under {len(data['holding'])} set(s)")
    _wrote(args.out, list(names) + (["holding/"] if data["holding"] else []))


def cmd_figures(args):
    start = time.monotonic()
    files = []
    _fig3(args, files)
    data = _fig4(args, files)
    # RPs counted as used: the most the RP system built on average at any Nc, rounded up.
    used = math.ceil(max(data["learners"]["rp"]["rps"]))
    cmd_memory(args, {"rp": used}, quiet=True)
    files.append("memory.md")
    print("\n".join(_fig4_table(data)))
    print()
    print("\n".join(_memory_summary(_params(args), {"rp": used})))
    print(f"wrote {', '.join(files)} in {args.out} ({time.monotonic() - start:.1f} s)")
