"""The Dask scale-out's cost, side by side in one run: the same maze-set study
(:func:`model.studies.mazes_study.mazes_study`, ``--sets`` sets x ``--seeds`` seeds x the
seven Nc x Q, PPC and RP, 20,000 steps) on local processes (the default), on a Dask
LocalCluster of two worker processes and of one, round after round (so that the machine's
load falls on each alike); then the scheduler's cost per task, from many tasks that do
nothing.

Each way is timed warm: this process has loaded the compiled kernels before the local
processes fork from it, and each cluster has run a small study before it is timed; the
cluster's start (its processes, their imports, the kernels loaded) is timed apart, a cost
of once per command. Beside the wall time, the CPU seconds the way spent: of this process
(with the scheduler's thread) and of the local processes, or of the cluster's workers (read
on each). Every figure is a median over the rounds, printed with the load averages; a
shared machine's load moves the CPU seconds less than the wall times. The results of every
way are checked to be the same. Asserts nothing else.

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


def cpu_seconds(who=resource.RUSAGE_SELF):
    """CPU seconds of this process (``RUSAGE_CHILDREN``: of its children that have
    ended)."""
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def workers_cpu(client):
    """CPU seconds of the cluster's workers so far, summed (0 without a cluster)."""
    return sum(client.run(cpu_seconds).values()) if client else 0.0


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


def small_study(workers):
    return mazes_study(1, 2, steps=500, workers=workers, progress=False)


def timed_way(address, workers, sets, seeds):
    """One way's start (wall s; None for local processes), wall s, CPU s and results."""
    start = time.perf_counter()
    with session(address, workers) as client:
        if client:
            client.wait_for_workers(workers)
            small_study(workers)                    # the workers load the kernels
        started = time.perf_counter() - start if client else None
        cpu = cpu_seconds() + cpu_seconds(resource.RUSAGE_CHILDREN) + workers_cpu(client)
        t = time.perf_counter()
        data = mazes_study(sets, seeds, workers=workers, progress=False)
        wall = time.perf_counter() - t
        cpu = cpu_seconds() + cpu_seconds(resource.RUSAGE_CHILDREN) + workers_cpu(client) \
            - cpu
    return started, wall, cpu, (data["sets"], data["reference"])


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
    small_study(1)                                  # the kernels loaded here, for the forks
    ways = {"local processes (2)": (None, 2), "Dask LocalCluster, 2 workers": ("local", 2),
            "Dask LocalCluster, 1 worker": ("local", 1)}
    figures = {w: [] for w in ways}
    results = {}
    for r in range(args.rounds):
        for way, (address, workers) in ways.items():
            started, wall, cpu, results[way] = timed_way(address, workers, args.sets,
                                                         args.seeds)
            figures[way].append((started, wall, cpu))
            print(f"  round {r + 1} {way:30s} {wall:6.1f} s wall, {cpu:6.1f} CPU s"
                  + (f", started in {started:.1f} s" if started else "")
                  + f"  ({load()})", flush=True)
    same = len({repr(v) for v in results.values()}) == 1
    med = {w: [statistics.median(f[i] for f in fs) if fs[0][i] is not None else None
               for i in range(3)] for w, fs in figures.items()}
    _, base, cpu_base = med["local processes (2)"]
    print(f"\nmedians ({load()}); results the same every way: {same}")
    for way, (started, wall, cpu) in med.items():
        print(f"  {way:30s} {wall:6.1f} s wall ({runs / wall:5.0f} runs/s, x{wall / base:.3f}"
              f" of local), {cpu:6.1f} CPU s (x{cpu / cpu_base:.3f})"
              + (f"; started in {started:.1f} s" if started else ""))
    one, two = med["Dask LocalCluster, 1 worker"][1], med["Dask LocalCluster, 2 workers"][1]
    print(f"  two workers against one: {one / two:.2f} times as fast")
    bulk, trip = per_task_overhead(args.tasks)
    print(f"\nscheduler's cost per task ({args.tasks} tasks that do nothing, two workers): "
          f"{bulk * 1e3:.2f} ms a task submitted together, {trip * 1e3:.2f} ms a round "
          f"trip one at a time ({load()})")


if __name__ == "__main__":
    main()
