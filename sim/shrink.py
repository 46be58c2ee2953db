"""Shrinking a failing configuration to a small one that still fails: greedy, one
simplification at a time, each kept only if the run still fails (as property-based testing
tools shrink a counterexample)."""

import dataclasses

from model.params import Params

__all__ = ["simplifications", "shrink"]


def simplifications(cfg, failed_at=None):
    """Changes that make ``cfg`` simpler, the most promising first, each as ``(what,
    changes)``. ``failed_at``: the number of records the failing run had checked when it
    failed (the failing one included)."""
    if failed_at is not None and failed_at + 1 < cfg.steps:
        # the failure is in the last record checked, or in the action after it
        yield "steps up to the failure", dict(steps=max(1, failed_at))
        yield "steps up to the failure and one more", dict(steps=failed_at + 1)
    elif cfg.steps > 20:
        yield "half the steps", dict(steps=cfg.steps // 2)
    if cfg.resets:
        yield "no resets", dict(resets=[])
        for i in range(len(cfg.resets)):
            yield f"without reset {i}", dict(resets=cfg.resets[:i] + cfg.resets[i + 1:])
    if cfg.bad_state_at is not None:
        yield "no bad state", dict(bad_state_at=None)
    if cfg.stalls or cfg.action_receiver or cfg.trace_receiver:
        yield "no stalls, receivers always ready", dict(stalls=False, action_receiver=None,
                                                        trace_receiver=None)
    if cfg.stalls:
        yield "no stalls", dict(stalls=False)
    for name in ("action_receiver", "trace_receiver"):
        if getattr(cfg, name) not in (None, "ready"):
            yield f"{name} always ready", {name: "ready"}
    if cfg.mazes is not None and cfg.mazes.count("maze ") > 1:
        first = cfg.mazes.split("maze ")[1]
        yield "one maze", dict(mazes="maze " + first)
    if cfg.nc < cfg.steps and cfg.random_observations is None:
        yield "no maze switch", dict(nc=cfg.steps)
    defaults = Params()
    for name, value in sorted(cfg.params.items()):
        if value != getattr(defaults, name) and name not in ("rows", "cols"):
            params = {k: v for k, v in cfg.params.items() if k != name}
            yield f"{name} at its default", dict(params=params)


def shrink(cfg, run, failed_at=None, budget=40, log=None):
    """Shrink ``cfg``, whose run fails, with at most ``budget`` runs.

    ``run(cfg)`` runs a configuration and returns ``None`` if it passes, else the number of
    records it checked before it failed. Returns the smallest failing configuration found,
    the number of runs made, and the simplifications kept."""
    runs = 0
    kept = []
    progress = True
    while progress and runs < budget:
        progress = False
        for what, changes in simplifications(cfg, failed_at):
            if runs >= budget:
                break
            try:
                candidate = dataclasses.replace(cfg, **changes)
            except ValueError:
                continue            # not a valid configuration (a parameter's default
                                    # clashes with the others): not tried
            runs += 1
            result = run(candidate)
            if log:
                log(f"  shrink {runs}: {what}: {'fails' if result is not None else 'passes'}")
            if result is not None:
                cfg, failed_at = candidate, result
                kept.append(what)
                progress = True
                break
    return cfg, runs, kept
