"""The Dask scale-out's cost, side by side in one run: the same maze-set study
(:func:`model.studies.mazes_study.mazes_study`, ``--sets`` sets x ``--seeds`` seeds x the
seven Nc x Q, PPC and RP, 20,000 steps) on local processes (the default), on a Dask
LocalCluster of two worker processes and of one, round after round (so that the machine's
load falls on each alike); then the scheduler's cost per task, from many tasks that do
nothing. Every figure is a median over the rounds, printed with the load averages; beside
the wall time, the CPU seconds every process of the way spent (this one and its children,
the workers among them, once they have ended), which a shared machine's load moves less.
The results of every way are checked to be the same. Asserts nothing else.

    python benchmarks/dask_speed.py [--sets 20] [--seeds 20] [--rounds 3] [--tasks 2000]
"""

import argparse
import os
import resource
import statistics
import time

from model.cluster import session
from model.studies.mazes_study import mazes_study, runs_per_set
from model.studies.sweep import FIG4_NC


def load():
    return "load " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def cpu_seconds():
    """CPU seconds of this process and of its children that have ended."""
    return sum(r.ru_utime + r.ru_stime for r in (resource.getrusage(resource.RUSAGE_SELF),
                                                  resource.getrusage(resource.RUSAGE_CHILDREN)))


def nothing(x):
    """A task that does nothing: what remains is the scheduler's cost."""
    return x


def per_task_overhead(tasks):
    """Seconds per task of ``tasks`` tasks that do nothing on a two-worker LocalCluster,
    all submitted at once and gathered (the scheduler's throughput), and of one submitted
    after another (a task's round trip)."""
    with session("local", 2) as client:
        client.wait_for_workers(2)
        client.gather(client.map(nothing, range(100), pure=False))     # warm
        t = time.perf_counter()
        client.gather(client.map(nothing, range(tasks), pure=False))
        bulk = (time.perf_counter() - t) / tasks
        t = time.perf_counter()
        for i in range(200):
            client.submit(nothing, i, pure=False).result()
        trip = (time.perf_counter() - t) / 200
    return bulk, trip


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sets", type=int, default=20)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--tasks", type=int, default=2000)
    args = ap.parse_args()
    runs = (args.sets + 1) * runs_per_set(args.seeds, FIG4_NC)
    print(f"maze-set study: {args.sets} sets and the reference x {args.seeds} seeds, "
          f"{runs} runs of 20,000 steps; {args.rounds} rounds; {load()}")
    ways = {"local processes (2)": (None, 2), "Dask LocalCluster, 2 workers": ("local", 2),
            "Dask LocalCluster, 1 worker": ("local", 1)}
    walls = {w: [] for w in ways}
    cpus = {w: [] for w in ways}
    results = {}
    for r in range(args.rounds):
        for way, (address, workers) in ways.items():
            cpu = cpu_seconds()
            with session(address, workers) as client:
                if client:
                    client.wait_for_workers(workers)
                t = time.perf_counter()
                data = mazes_study(args.sets, args.seeds, workers=workers, progress=False)
                walls[way].append(time.perf_counter() - t)
            cpus[way].append(cpu_seconds() - cpu)      # the workers have ended: counted
            results[way] = (data["sets"], data["reference"])
            print(f"  round {r + 1} {way:30s} {walls[way][-1]:7.1f} s wall, "
                  f"{cpus[way][-1]:6.1f} CPU s  ({load()})", flush=True)
    same = len({repr(v) for v in results.values()}) == 1
    base = statistics.median(walls["local processes (2)"])
    print(f"\nmedians ({load()}); results the same every way: {same}")
    cpu_base = statistics.median(cpus["local processes (2)"])
    for way, w in walls.items():
        m, c = statistics.median(w), statistics.median(cpus[way])
        print(f"  {way:30s} {m:7.1f} s wall ({runs / m:5.0f} runs/s, x{m / base:.3f} of "
              f"local), {c:6.1f} CPU s (x{c / cpu_base:.3f} of local)")
    one, two = (statistics.median(walls[f"Dask LocalCluster, {n}"])
                for n in ("1 worker", "2 workers"))
    print(f"  two workers against one: {one / two:.2f} times as fast")
    bulk, trip = per_task_overhead(args.tasks)
    print(f"\nscheduler's cost per task ({args.tasks} tasks that do nothing, two workers): "
          f"{bulk * 1e3:.2f} ms a task submitted together, {trip * 1e3:.2f} ms a round "
          f"trip one at a time ({load()})")


if __name__ == "__main__":
    main()
