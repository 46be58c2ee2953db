"""The lockstep batch against the scalar model, measured in the same run: the time per seed
of the Fig. 4 sweep's core learners (Q-learning, PPC and the RP system in fixed point at
the seven Nc, and the oracle) run one run at a time with :func:`model.run.run`, and run in
lockstep batches by :func:`model.studies.experiments.sweep`, both on one process, and the ratio.
Then the whole Fig. 4 sweep (MMRL included) on every core. Prints figures with the load;
asserts nothing.

    python benchmarks/batch_speed.py [--seeds 100] [--scalar-seeds 2] [--no-fig4]
"""

import argparse
import os
import statistics
import time

from model import LEARNERS, run
from model.studies.experiments import FIG4_NC, fig4, oracle_reward, sweep


def scalar_seed(seed, steps):
    """Seconds to run one seed of the sweep's core learners and oracle, one run at a time."""
    t = time.perf_counter()
    for nc in FIG4_NC:
        for learner in LEARNERS:
            run(learner, nc, seed, steps)
        oracle_reward(nc, seed, steps)
    return time.perf_counter() - t


def load():
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100, help="seeds of the batched sweep")
    ap.add_argument("--scalar-seeds", type=int, default=2,
                    help="seeds run one run at a time (median time per seed)")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--no-fig4", action="store_true", help="skip the whole Fig. 4 sweep")
    args = ap.parse_args()
    print(f"load before: {load()} ({os.cpu_count()} cores)")
    runs = len(FIG4_NC) * (len(LEARNERS) + 1)
    per_seed = statistics.median(scalar_seed(s, args.steps) for s in range(args.scalar_seeds))
    print(f"one run at a time (model.run.run), 1 process: {per_seed:.2f} s per seed "
          f"({runs} runs; median of {args.scalar_seeds} seeds)")
    t = time.perf_counter()
    sweep(LEARNERS + ("oracle",), FIG4_NC, args.seeds, args.steps, workers=1, progress=False)
    batched = (time.perf_counter() - t) / args.seeds
    print(f"lockstep batches (model.engine.batch), 1 process: {batched:.3f} s per seed "
          f"({runs * args.seeds} runs in one batch of the learners and one of the oracle)")
    print(f"ratio: {per_seed / batched:.1f}x faster per seed (load {load()})")
    if not args.no_fig4:
        t = time.perf_counter()
        fig4(seeds=args.seeds, steps=args.steps, progress=False)
        print(f"whole Fig. 4 sweep, MMRL included, {args.seeds} seeds on {os.cpu_count()} "
              f"processes: {time.perf_counter() - t:.1f} s wall (load {load()})")


if __name__ == "__main__":
    main()
