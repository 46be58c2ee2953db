"""Golden model speed: learner steps per second (one process), and the wall time of the full
default Fig. 4 sweep on every core. Prints figures; asserts nothing.

    python benchmarks/model_speed.py [--repeat N] [--no-sweep]
"""

import argparse
import os
import statistics
import time

from model import ALL_LEARNERS, LEARNERS, run
from model.mmrl import run_batch
from model.studies.experiments import fig4


def steps_per_second(learner, mode, steps=20000, repeat=5):
    rates = []
    for seed in range(repeat):
        t = time.perf_counter()
        run(learner, nc=1000, seed=seed, steps=steps, mode=mode)
        rates.append(steps / (time.perf_counter() - t))
    return statistics.median(rates)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-sweep", action="store_true")
    args = ap.parse_args()
    print(f"{'learner':8s} {'mode':6s} {'steps/s (median of ' + str(args.repeat) + ')':>24s}")
    for mode in ("fixed", "float"):
        for learner in ALL_LEARNERS:
            if learner in LEARNERS or mode == "float":
                rate = steps_per_second(learner, mode, repeat=args.repeat)
                print(f"{learner:8s} {mode:6s} {rate:24,.0f}")
    tasks = [(1000, seed) for seed in range(20)]
    t = time.perf_counter()
    run_batch(tasks, 20000)
    rate = len(tasks) * 20000 / (time.perf_counter() - t)
    print(f"{'mmrl':8s} {'float':6s} {rate:24,.0f}  (20 runs in lockstep, as the sweep runs it)")
    if not args.no_sweep:
        t = time.perf_counter()
        data = fig4(progress=False)
        wall = time.perf_counter() - t
        runs = (len(data["learners"]) + 1) * len(data["nc"]) * data["seeds"]
        print(f"Fig. 4 sweep (fixed, {runs} runs of {data['steps']} steps, "
              f"{os.cpu_count()} processes): {wall:.1f} s wall, "
              f"{runs * data['steps'] / wall:,.0f} steps/s overall")


if __name__ == "__main__":
    main()
