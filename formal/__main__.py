"""``python -m formal [--quick] [--out build/formal] [--jobs N] [--only NAME ...]``: run the
formal proofs of the learner core (SymbiYosys from PyPI) and write ``<out>/summary.json``.
Exits 0 when every task ended as expected (the broken variants failing), 1 otherwise, 2 when
the tools are missing."""

import argparse
import fnmatch
import os
import sys

from eda.yowasp import MissingTool

from . import flow
from .tasks import PARAMS, quick_tasks, tasks


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m formal", description=__doc__)
    ap.add_argument("--quick", action="store_true",
                    help="the quick subset (what make test runs)")
    ap.add_argument("--out", default="build/formal")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2,
                    help="tasks run at once (default: the cores)")
    ap.add_argument("--only", action="append", metavar="PATTERN", default=[],
                    help="run only the tasks whose name matches (shell pattern; repeatable)")
    ap.add_argument("--list", action="store_true", help="list the tasks and exit")
    args = ap.parse_args(argv)
    chosen = quick_tasks() if args.quick else tasks()
    if args.only:
        chosen = [t for t in chosen if any(fnmatch.fnmatch(t.name, p) for p in args.only)]
        if not chosen:
            print("error: no task matches " + ", ".join(args.only), file=sys.stderr)
            return 2
    if args.list:
        for t in chosen:
            print(f"{t.name:<45} {t.kind:<10} depth {t.depth:<3} expect {t.expect}")
        return 0
    command = "python -m formal" + (" " + " ".join(argv if argv is not None
                                                   else sys.argv[1:])).rstrip()
    print(f"{len(chosen)} tasks on {args.jobs} jobs, results in {args.out}", flush=True)
    try:
        summary = flow.run(chosen, out=args.out, jobs=args.jobs,
                           report=lambda line: print(line, flush=True), command=command,
                           params={name: {k: v for k, v in p.to_dict().items()
                                         if not k.startswith("mmrl_")}
                                  for name, p in PARAMS.items()})
    except MissingTool as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    bad = [e for e in summary["properties"] if not e["ok"]]
    print(f"{len(summary['properties']) - len(bad)} of {len(summary['properties'])} as "
          f"expected in {summary['wall_seconds']:.0f} s "
          f"(load average {summary['load_average'][0]:.2f}); "
          f"wrote {os.path.join(args.out, 'summary.json')}")
    for e in bad:
        print(f"  NOT AS EXPECTED: {e['name']}: {e['status']} (expected {e['expect']})"
              + (f": {'; '.join(e['failed'])}" if e.get("failed") else "")
              + (f": {e['error']}" if e.get("error") else ""))
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
