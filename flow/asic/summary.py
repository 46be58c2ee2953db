"""The LSI flow's summary of every design built: ``summary.json`` (each design's entry, the
latest run's) and ``summary.md`` (one table); and the copy the docs quote
(:func:`publish`): the summary of the designs the README reports, its table in the README
between markers, and the routed layout's picture."""

import json
import shutil
from pathlib import Path

from model.output import write_atomic

__all__ = ["merge_summary", "summary_markdown", "publish", "readme_table", "layout_picture",
           "TABLE_MARKERS", "PUBLISHED", "PUBLISHED_DESIGNS"]

#: Where the docs keep the summary they quote, and the picture of the layout.
PUBLISHED = {"summary": Path("docs/data/lsi_summary.json"),
             "picture": Path("docs/figures/layout_core_small.png")}
#: The designs the README reports.
PUBLISHED_DESIGNS = ("core-small", "core")
#: The README's table of the LSI flow sits between these lines.
TABLE_MARKERS = ("<!-- the LSI table: python -m flow.asic.summary writes it -->",
                 "<!-- end of the LSI table -->")


def merge_summary(out):
    """Every design's latest entry in ``out`` (``out/DESIGN/summary.json``), read back."""
    designs = {}
    for path in sorted(Path(out).glob("*/summary.json")):
        try:
            entry = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(entry, dict) and "design" in entry:
            designs[entry.get("build", entry["design"])] = entry
    return {"designs": designs}


def _gls(entry, kind):
    run = entry.get("gls", {}).get(kind)
    if not run:
        return "-"
    return f"{run['steps']:,} steps, {run['mismatches']} mismatches"


def _fmax(e):
    f = e["fmax_mhz"]
    inner = e.get("registers_only", {})
    if "routed" in f:
        text = f"{f['routed']:.1f} routed ({f['placed']:.1f} placed"
        kind = "routed"
    else:
        text = f"{f['synthesized']:.1f} synthesized (not placed"
        kind = "synthesized"
    if inner.get(kind):
        text += f"; registers only {inner[kind]['fmax_mhz']:.1f}"
    return text + ")"


def summary_markdown(everything):
    """One row a design: cells, area, Fmax, speed, power, energy, the checks."""
    rows = ["| design | cells (flip-flops) | area, um^2: cells / die | Fmax (MHz) "
            "| learning steps/s | power (mW) | nJ per step | DRC errors | LVS "
            "| gate level: synthesized | gate level: routed, SDF |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---|---|---|"]
    for name, e in everything["designs"].items():
        area = e["area_um2"]
        die = (f" / {area['die']:,.0f} ({area['utilisation']:.0%})" if "die" in area
               else " / (not placed)")
        speed = f"{e['steps_per_s'] / 1e6:.1f} M" if e.get("steps_per_s") else "-"
        power = e.get("power_mw", {}).get("total")
        energy = f"{e['nj_per_step']:.3f}" if power is not None else "-"
        lvs = ("match" if e["lvs_match"] else "MISMATCH") if "lvs_match" in e else "-"
        rows.append(f"| {name} | {e['cells']:,} ({e['flip_flops']:,}) | "
                    f"{area['cells']:,.0f}{die} | {_fmax(e)} | "
                    f"{speed} | {'-' if power is None else f'{power:.1f}'} | {energy} | "
                    f"{e.get('drc_errors', '-')} | {lvs} | {_gls(e, 'synthesized')} | "
                    f"{_gls(e, 'routed')} |")
    return "\n".join(rows) + "\n"


def readme_table(readme_text):
    """The table between :data:`TABLE_MARKERS` in the README's text (None: no markers)."""
    start, end = (readme_text.find(m) for m in TABLE_MARKERS)
    if start < 0 or end < start:
        return None
    return readme_text[start + len(TABLE_MARKERS[0]):end].strip("\n") + "\n"


def layout_picture(published):
    """The routed layout's picture the docs show (``core-small``'s), None without one."""
    picture = published["designs"].get("core-small", {}).get("layout_png")
    return picture if picture and Path(picture).exists() else None


def publish(out="build/asic", designs=PUBLISHED_DESIGNS, root="."):
    """Copy what the docs quote from the flow's outputs in ``out``: the entries of
    ``designs`` (complete ones only) into :data:`PUBLISHED` ``summary``, their table into the
    README between :data:`TABLE_MARKERS`, and ``core-small``'s layout picture. Returns the
    published summary; a design missing or unfinished raises ``ValueError`` naming it."""
    everything = merge_summary(out)["designs"]
    chosen = {}
    for name in designs:
        entry = everything.get(name)
        if entry is None or not entry.get("complete"):
            raise ValueError(f"{out}/{name}/summary.json: missing or unfinished "
                             f"(run make asic DESIGN={name} first)")
        chosen[name] = entry
    root = Path(root)
    published = {"designs": chosen}
    target = root / PUBLISHED["summary"]
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(str(target), json.dumps(published, indent=1) + "\n")
    readme = root / "README.md"
    text = readme.read_text()
    if readme_table(text) is None:
        raise ValueError(f"{readme}: no LSI table markers ({TABLE_MARKERS[0]})")
    head, rest = text.split(TABLE_MARKERS[0], 1)
    _, tail = rest.split(TABLE_MARKERS[1], 1)
    write_atomic(str(readme), head + TABLE_MARKERS[0] + "\n" + summary_markdown(published)
                 + TABLE_MARKERS[1] + tail)
    picture = layout_picture(published)
    if picture:
        shutil.copy(picture, root / PUBLISHED["picture"])
    return published


def main(argv=None):
    """``python -m flow.asic.summary [--out build/asic] [--design NAME ...]``:
    :func:`publish`."""
    import argparse
    import sys
    ap = argparse.ArgumentParser(prog="python -m flow.asic.summary", description=(
        "copy the LSI flow's summary of core-small and core (or --design's) into "
        "docs/data, its table into the README and the routed layout's picture into "
        "docs/figures"))
    ap.add_argument("--out", default="build/asic")
    ap.add_argument("--design", action="append", default=None,
                    help="a design to publish (repeatable; default core-small and core)")
    args = ap.parse_args(argv)
    try:
        published = publish(args.out, designs=tuple(args.design or PUBLISHED_DESIGNS))
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {PUBLISHED['summary']} and the README's LSI table"
          + (f"; copied the layout's picture to {PUBLISHED['picture']}"
             if layout_picture(published) else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
