"""The LSI flow's summary of every design built: ``summary.json`` (each design's entry, the
latest run's) and ``summary.md`` (one table)."""

import json

__all__ = ["merge_summary", "summary_markdown"]


def merge_summary(path, entry):
    """The summary at ``path`` (if readable) with ``entry`` in place of its design's."""
    try:
        everything = json.loads(path.read_text())
        designs = dict(everything.get("designs", {}))
    except (OSError, ValueError, AttributeError):
        designs = {}
    designs[entry["design"]] = entry
    return {"designs": dict(sorted(designs.items()))}


def _gls(entry, kind):
    run = entry.get("gls", {}).get(kind)
    if not run:
        return "-"
    return f"{run['steps']:,} steps, {run['mismatches']} mismatches"


def summary_markdown(everything):
    """One row a design: cells, area, Fmax, speed, power, energy, the checks."""
    rows = ["| design | cells | area (cells / die, um^2) | Fmax routed (placed), MHz "
            "| learning steps/s | power (mW) | nJ per step | DRC errors | LVS "
            "| gate level: synthesized | gate level: routed, SDF |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---|---|---|"]
    for name, e in everything["designs"].items():
        area = e["area_um2"]
        power = e.get("power_mw", {}).get("total")
        rows.append(
            f"| {name} | {e['cells']:,} | {area['cells']:,.0f} / {area['die']:,.0f} "
            f"({area['utilisation']:.0%}) | {e['fmax_mhz']['routed']:.1f} "
            f"({e['fmax_mhz']['placed']:.1f}) | "
            f"{e['steps_per_s'] / 1e6:.1f} M | " if e.get("steps_per_s") else
            f"| {name} | {e['cells']:,} | {area['cells']:,.0f} / {area['die']:,.0f} "
            f"({area['utilisation']:.0%}) | {e['fmax_mhz']['routed']:.1f} "
            f"({e['fmax_mhz']['placed']:.1f}) | - | ")
        rows[-1] += (f"{power:.2f} | {e['nj_per_step']:.3f} | " if power is not None
                     else "- | - | ")
        rows[-1] += (f"{e['drc_errors']} | {'match' if e['lvs_match'] else 'MISMATCH'} | "
                     f"{_gls(e, 'synthesized')} | {_gls(e, 'routed')} |")
    return "\n".join(rows) + "\n"
