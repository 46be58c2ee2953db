"""What graywolf's effort costs: a design placed and routed at several efforts
(``TWSC*fast``) and seeds, each in a folder of its own, with the routed wire length, the
routed Fmax and the placement's time, and the machine's load. ``python
benchmarks/asic_effort.py [--design lfsr] [--fast 1 2 8] [--seeds 1 2 3] [--out DIR]``."""

import argparse
import os
import statistics
import sys
import tempfile

from flow.asic.project import PlaceOptions
from flow.asic.run import run


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--design", default="lfsr")
    ap.add_argument("--fast", type=int, nargs="+", default=[1, 2, 8])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    out = args.out or tempfile.mkdtemp(prefix="asic-effort-")
    print(f"{args.design}: graywolf's effort (TWSC*fast) against wire length, Fmax and time; "
          f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("fast | seed | wire (um) | Fmax routed (MHz) | place (s) | route (s)")
    rows = {}
    for fast in args.fast:
        for seed in args.seeds:
            entry = run(args.design, os.path.join(out, f"fast{fast}-seed{seed}"),
                        place=PlaceOptions(fast=fast, seed=seed), steps=1_000,
                        progress=lambda text: None)
            row = (entry["wire_length_um"], entry["fmax_mhz"]["routed"],
                   entry["seconds"]["place"], entry["seconds"]["route"])
            rows.setdefault(fast, []).append(row)
            print(f"{fast} | {seed} | {row[0]:,.0f} | {row[1]:.1f} | {row[2]:.0f} | "
                  f"{row[3]:.0f}", flush=True)
    print("medians: fast | wire (um) | Fmax (MHz) | place (s)")
    for fast, got in rows.items():
        print(f"{fast} | {statistics.median(r[0] for r in got):,.0f} | "
              f"{statistics.median(r[1] for r in got):.1f} | "
              f"{statistics.median(r[2] for r in got):.0f}")
    print(f"load at the end {os.getloadavg()[0]:.1f}; folders in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
