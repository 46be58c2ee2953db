"""The LSI flow's summary of every design built: ``summary.json`` (each design's entry, the
latest run's) and ``summary.md`` (one table)."""

import json
from pathlib import Path

__all__ = ["merge_summary", "summary_markdown"]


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
    if "routed" in f:
        return f"{f['routed']:.1f} routed ({f['placed']:.1f} placed)"
    return f"{f['synthesized']:.1f} synthesized (not placed)"


def summary_markdown(everything):
    """One row a design: cells, area, Fmax, speed, power, energy, the checks."""
    rows = ["| design | cells | area, um^2: cells / die | Fmax (MHz) | learning steps/s "
            "| power (mW) | nJ per step | DRC errors | LVS | gate level: synthesized "
            "| gate level: routed, SDF |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---|---|---|"]
    for name, e in everything["designs"].items():
        area = e["area_um2"]
        die = (f" / {area['die']:,.0f} ({area['utilisation']:.0%})" if "die" in area
               else " / (not placed)")
        speed = f"{e['steps_per_s'] / 1e6:.1f} M" if e.get("steps_per_s") else "-"
        power = e.get("power_mw", {}).get("total")
        energy = f"{e['nj_per_step']:.3f}" if power is not None else "-"
        lvs = ("match" if e["lvs_match"] else "MISMATCH") if "lvs_match" in e else "-"
        rows.append(f"| {name} | {e['cells']:,} | {area['cells']:,.0f}{die} | {_fmax(e)} | "
                    f"{speed} | {'-' if power is None else f'{power:.2f}'} | {energy} | "
                    f"{e.get('drc_errors', '-')} | {lvs} | {_gls(e, 'synthesized')} | "
                    f"{_gls(e, 'routed')} |")
    return "\n".join(rows) + "\n"
