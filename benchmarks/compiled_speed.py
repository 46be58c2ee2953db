"""The compiled engine's speed, side by side with the others in one run: learning steps per
second per core (CPU time of one process) for Q-learning, PPC and the RP system in fixed
point and float; then the default Fig. 4 sweep per seed (Q, PPC and RP at the seven Nc,
the oracle and MMRL, 20,000 steps) on the scalar model (one run at a time), the lockstep
batch, the compiled engine, and a plain-Python float reference of the same learners
written here (lists and locals, no numpy; its rewards are checked against the model's
float runs). Every figure is a median; the machine's load is printed with each. Asserts
nothing.

    python benchmarks/compiled_speed.py [--seeds 100] [--rounds 3] [--scalar-seeds 1]
"""

import argparse
import os
import statistics
import time

from model import LEARNERS, Params, World, run
from model.engine import compiled, compiled_mmrl
from model.learner import select_action
from model.lfsr import seed_state
from model.maze import default_mazes
from model.run import oracle_reward
from model.studies.experiments import FIG4_NC
from model.studies.sweep import sweep


def load():
    return "load " + " ".join(f"{x:.1f}" for x in os.getloadavg())


def steps_per_core(kind, mode, steps, repeats):
    """Median learning steps per CPU second of one process, over ``repeats`` runs."""
    rates = []
    for r in range(repeats):
        agent = compiled.CompiledRun(Params(), kind, mode, r, World(1000, r, 100),
                                     keep_trials=False)
        agent.advance(100)
        t = time.process_time()
        agent.advance(steps)
        rates.append(steps / (time.process_time() - t))
    return statistics.median(rates)


# -- a plain-Python float reference of the learners, for scale -----------------------------

def reference_run(kind, nc, seed, steps, p):
    """Q-learning, PPC or the RP system in float, written plainly: the total reward."""
    mazes = default_mazes()
    moves = [m.transitions() for m in mazes]
    world = World(nc, seed, p.trial_limit, mazes)       # only for its maze draws
    rng, maze = world.rng, world.maze
    n, alpha, gamma = p.n_states, p.alpha, p.gamma
    q = [0.0] * (4 * n)
    rps, cursor, write, window, filled, consec = [], 0, 0, 0, 0, 0
    mode, episode, tries, ppc_done = 0, False, 0, False
    visits = [0] * n
    lfsr, bits, eps = seed_state(seed), p.random_bits, p.epsilon_count
    mask_k, thr, k = (1 << p.rate_window) - 1, p.rate_count_threshold, p.rate_window
    state, reward, end, prev, total, trial_steps = mazes[maze].start, 0, False, -1, 0, 0
    for t in range(1, steps + 1):
        if prev >= 0:
            b = state * 4
            target = reward if end else reward + gamma * max(q[b:b + 4])
            q[prev] += alpha * (target - q[prev])
            if end and kind != "q":
                window = ((window << 1) | reward) & mask_k
                filled = min(filled + 1, k)
                below = filled == k and bin(window).count("1") < thr
                consec = min(consec + 1, p.success_run) if reward else 0
                if mode == 1:
                    if reward:
                        mode = 2
                    elif tries < len(rps):
                        cursor, tries, mode = (cursor + 1) % len(rps), tries + 1, 1
                        q = [0.0] * (4 * n)
                        for s, a in enumerate(rps[cursor]):
                            q[4 * s + a] = p.q_load
                        window = filled = 0
                    else:
                        mode = 0
                elif below:
                    if not episode:
                        episode, tries, ppc_done = True, 0, False
                    if tries < len(rps):
                        cursor, tries, mode = (cursor + 1) % len(rps), tries + 1, 1
                        q = [0.0] * (4 * n)
                        for s, a in enumerate(rps[cursor]):
                            q[4 * s + a] = p.q_load
                        window = filled = 0
                    else:
                        mode = 0
                        if not reward and not ppc_done:
                            for s in range(n):
                                if visits[s] >= p.visit_threshold:
                                    row = q[4 * s:4 * s + 4]
                                    q[4 * s + row.index(max(row))] = 0.0
                            ppc_done = True
                if kind == "rp" and mode == 0 and consec >= p.success_run:
                    pi = [q[b:b + 4].index(max(q[b:b + 4])) for b in range(0, 4 * n, 4)]
                    if not any(sum(x == y for x, y in zip(pi, r)) >= p.corr_threshold * n
                               for r in rps):
                        if len(rps) < p.rp_slots:
                            rps.append(pi)
                        else:
                            rps[write] = pi
                        cursor, write = write, (write + 1) % p.rp_slots
                    mode = 2
                if episode and consec >= p.success_run:
                    episode = False
                visits = [0] * n
        r = lfsr
        draw = ((r >> (31 - bits)) ^ (r >> (28 - bits))) & ((1 << bits) - 1)
        lfsr = ((r << bits) | draw) & 0x7FFFFFFF
        b = state * 4
        action = select_action(q[b:b + 4], draw, eps)
        if visits[state] < p.visit_threshold:
            visits[state] += 1
        prev = b + action
        m = mazes[maze]
        s = moves[maze][b + action]
        trial_steps += 1
        reward, end = (1, True) if s == m.goal else (0, trial_steps >= p.trial_limit)
        if end:
            total += reward
            trial_steps = 0
        if t % nc == 0:
            maze = rng.randrange(len(mazes))
            if s in mazes[maze].walls or s == mazes[maze].goal:
                s = mazes[maze].start
        state = mazes[maze].start if end else s
    return total


# -- one seed of Fig. 4 on each engine ------------------------------------------------------

def timed(call):
    """``(wall seconds, CPU seconds of this process)`` of ``call()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def scalar_seed(seed, steps):
    for nc in FIG4_NC:
        for learner in LEARNERS:
            run(learner, nc, seed, steps)
        run("mmrl", nc, seed, steps, "float")
        oracle_reward(nc, seed, steps)


def engine_sweep(engine, first, seeds, steps):
    """Fig. 4's runs of ``seeds`` seeds from ``first`` on, one process."""
    if engine == "learners":        # the reference's sweep only: Q, PPC and RP
        compiled.run_many([(l, nc, s) for l in LEARNERS for nc in FIG4_NC
                           for s in range(first, first + seeds)], steps)
        return
    if engine == "batch":
        sweep(LEARNERS + ("mmrl", "oracle"), FIG4_NC, seeds, steps, workers=1,
              progress=False, engine="batch")
        return
    span = range(first, first + seeds)
    compiled.run_many([(l, nc, s) for l in LEARNERS + ("oracle",) for nc in FIG4_NC
                       for s in span], steps)
    compiled_mmrl.run_batch([(nc, s) for nc in FIG4_NC for s in span], steps,
                            keep_trials=False)


def per_seed(rounds):
    """Each engine's median wall and CPU seconds per seed over its rounds."""
    return {name: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v))
            for name, v in rounds.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100,
                    help="seeds of the whole Fig. 4 sweep on every core")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of the side-by-side per-seed figures (one seed of the "
                         "reference, 20 of the compiled engine and of the batch a round)")
    ap.add_argument("--scalar-seeds", type=int, default=1,
                    help="seeds run one run at a time on the scalar model")
    ap.add_argument("--repeats", type=int, default=5, help="runs per steps/s figure")
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, {load()}")
    compiled.run("rp", 100, 0, 100)                    # compiled (or loaded) before timing
    compiled.run("q", 100, 0, 100, "float")
    compiled_mmrl.run_batch([(100, 0)], 100)
    for mode in ("fixed", "float"):
        figures = [f"{kind} {steps_per_core(kind, mode, 2_000_000, args.repeats) / 1e6:.1f} M"
                   for kind in LEARNERS]
        print(f"compiled engine, {mode}: learning steps/s per core (CPU time, median of "
              f"{args.repeats}): {', '.join(figures)} ({load()})")
    ok = all(reference_run(k, nc, 0, 5000, Params()) == run(k, nc, 0, 5000, "float").total_reward
             for k in LEARNERS for nc in (100, 1000))
    print(f"plain-Python float reference: its rewards are the model's float runs': "
          f"{'yes' if ok else 'NO'}")
    print(f"Fig. 4 per seed, one process, the engines in turn in each of {args.rounds} "
          f"rounds ({load()}):")
    rounds = {"reference": [], "compiled": [], "learners": [], "batch": []}
    for r in range(args.rounds):
        rounds["reference"].append(timed(lambda: [reference_run(k, nc, r, args.steps, Params())
                                                  for nc in FIG4_NC for k in LEARNERS]))
        w, c = timed(lambda: engine_sweep("compiled", 20 * r, 20, args.steps))
        rounds["compiled"].append((w / 20, c / 20))
        w, c = timed(lambda: engine_sweep("learners", 20 * r, 20, args.steps))
        rounds["learners"].append((w / 20, c / 20))
        w, c = timed(lambda: engine_sweep("batch", 0, 20, args.steps))
        rounds["batch"].append((w / 20, c / 20))
    rounds["scalar"] = [timed(lambda: scalar_seed(s, args.steps))
                        for s in range(args.scalar_seeds)]
    med = per_seed(rounds)
    names = {"reference": "plain-Python float reference (Q, PPC, RP at 7 Nc; no MMRL, "
                          "no oracle)",
             "scalar": "scalar model, one run at a time (+ MMRL, oracle)",
             "batch": "lockstep batch (+ MMRL, oracle), 20 seeds a round",
             "compiled": "compiled engine (+ MMRL, oracle), 20 seeds a round",
             "learners": "compiled engine, the reference's sweep (Q, PPC, RP at 7 Nc)"}
    for name in ("reference", "scalar", "batch", "compiled", "learners"):
        print(f"  {names[name]}: {med[name][0]:.4f} s wall, {med[name][1]:.4f} s CPU")
    ref, comp = med["reference"], med["compiled"]
    print(f"  compiled vs reference: {ref[0] / comp[0]:.1f}x wall, {ref[1] / comp[1]:.1f}x "
          f"CPU; vs scalar {med['scalar'][1] / comp[1]:.0f}x, vs batch "
          f"{med['batch'][1] / comp[1]:.1f}x CPU; the reference's sweep alone "
          f"{ref[1] / med['learners'][1]:.1f}x CPU ({load()})")
    from model.studies.experiments import fig4
    wall, _ = timed(lambda: fig4(seeds=args.seeds, steps=args.steps, progress=False))
    print(f"the default Fig. 4 ({args.seeds} seeds, MMRL included, {os.cpu_count()} "
          f"processes, compiled engine): {wall:.1f} s wall, {wall / args.seeds:.4f} s a seed, "
          f"{ref[0] * args.seeds / wall:.1f}x the reference's wall per seed ({load()})")


if __name__ == "__main__":
    main()
