"""The proof tasks of ``make formal`` and of its quick subset.

Three parameter sets (:data:`PARAMS`): ``small`` (2x2 grid, 2 RP slots, 8-bit Q) keeps the
proofs and the deep covers short; ``odd`` (2x3 grid: 6 states, so states 6 and 7 are out of
the grid; K = V = S = 5 and 3 RP slots, so that no counter's bound is its register's top
value) and ``default`` (the project's parameters, 5x5 grid, 24-bit Q) check the same
properties at sizes where the ranges are not powers of two.
"""

import functools

from hdl.core.learner_core import LearnerCore
from model.params import Params

from . import cone
from .flow import Task
from .harness import BrokenCore, CoreHarness, QTableModelHarness, payload_registers, response_bound

__all__ = ["PARAMS", "tasks", "quick_tasks"]

PARAMS = {
    "small": Params(rows=2, cols=2, rp_slots=2, q_width=8, q_frac=6, coef_frac=3,
                    success_run=2),
    "odd": Params(rows=2, cols=3, rp_slots=3, q_width=8, q_frac=6, coef_frac=3,
                  success_run=5, rate_window=5, visit_threshold=5),
    "default": Params(),
}

#: Scripted covers (learner code, seed, rewards of the successive trials, each one step):
#: the rp learner adds its policy (trials 2, 3), detects and loads it (4, 5), rejects it
#: (6), eliminates the relearned one (7, 8), detects, loads (9, 10) and accepts it (11);
#: the ppc learner detects and corrects (2 to 4); the q learner learns a value above
#: q_load (one state, reward every trial).
SCRIPT_RP = (2, 1, (0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 1, 1))
SCRIPT_PPC = (1, 1, (0, 0, 0, 0, 0))
SCRIPT_Q = (0, 1, (0, 1))


def _harness(params, checks, **options):
    return functools.partial(CoreHarness, PARAMS[params], tuple(checks), **options)


def _prove(name, what, params, checks, depth=1, **options):
    return Task(f"{name}.{params}", "prove", depth, _harness(params, checks, **options),
                params=params, what=what)


def tasks():
    """Every task of ``make formal``, in the order of the summary."""
    out = []
    sets = ("small", "odd", "default")

    what = ("stream rules: no valid/ready in reset; action and trace valid held until the "
            "transfer, the trace payload and every register the action payload is computed "
            "from held while it waits")
    out += [_prove("stream", what, p, ["stream"]) for p in sets]
    out += [_prove("stream.lookahead", what + " (look-ahead core)", "small", ["stream"],
                   lookahead=True)]
    out += [_prove("stream.any_reset", "stream rules with the reset free on every clock",
                   "small", ["stream"], resets="any")]
    for p in ("small", "default"):
        for lookahead in (False, True):
            tag = ".lookahead" if lookahead else ""
            out.append(Task(
                f"valid_not_from_ready{tag}.{p}", "structural", 0,
                functools.partial(LearnerCore, PARAMS[p], lookahead), params=p,
                what="no valid depends on a ready within a clock (action.valid, "
                     "trace.valid against action.ready, trace.ready)",
                analyse=functools.partial(cone.independent,
                                          outputs=("action__valid", "trace__valid"),
                                          inputs=("action__ready", "trace__ready"))))
            out.append(Task(
                f"action_payload_from_registers{tag}.{p}", "structural", 0,
                functools.partial(LearnerCore, PARAMS[p], lookahead), params=p,
                what="the action payload is computed from the registers the stream proof "
                     "holds still, and from no input",
                analyse=functools.partial(cone.computed_from, output="action__payload",
                                          nets=payload_registers(lookahead))))

    what = ("one action per observation taken, none without one; trace records never "
            "ahead of the actions, at most 2 behind")
    out += [_prove("transfers", what, p, ["transfers"]) for p in sets]
    out += [_prove("transfers.lookahead", what + " (look-ahead core)", "small",
                   ["transfers"], lookahead=True)]

    for p in sets:
        bound = response_bound(PARAMS[p])
        out.append(_prove("response", f"with both receivers always ready, an observation "
                          f"taken gets its action within {bound} clocks (1 + the longest "
                          f"burst, correlate and add)", p, ["response"], receivers="ready"))
    bound = response_bound(PARAMS["small"], lookahead=True)
    out.append(_prove("response.lookahead", f"the same for the look-ahead core, within "
                      f"{bound} clocks (2 more for an observation taken without a commit)",
                      "small", ["response"], receivers="ready", lookahead=True))
    small_bound = response_bound(PARAMS["small"])
    out.append(Task("response_bound_reached.small", "cover", 25,
                    _harness("small", ["response_tight"], receivers="ready"), params="small",
                    cost=50, what=f"the response bound ({small_bound} clocks) is reached"))
    out.append(Task("false.response_bound_minus_one.small", "bmc", 25,
                    _harness("small", ["response"], receivers="ready", response_slack=-1),
                    params="small", expect="fail", cost=300,
                    what=f"a false claim (the response within {small_bound - 1} clocks) "
                         f"must fail with a counterexample"))

    what = ("cursor < max(n_rps, 1), n_rps <= rp_slots, mode in {learn, try, hold}, the "
            "FSM in one of its states, tries <= n_rps")
    out += [_prove("control", what, p, ["control"]) for p in sets]
    what = ("no counter wraps: R fill <= K, R count <= fill, visit counters <= V, success "
            "run <= S, scan within its range in each FSM state")
    out += [_prove("counters", what, p, ["counters"]) for p in sets]

    for p in ("small", "default"):
        out.append(_prove("q_nonnegative", "with any rewards, every Q value, every value "
                          "written to the Q-table, the row read and the TD step's previous "
                          "value stay >= 0", p, ["q_range"], qtable="registers"))
        out.append(_prove("q_at_most_one", "with rewards only at trial ends (the "
                          "contract's world), the same stay within [0, 1.0] (2**q_frac)",
                          p, ["q_range"], qtable="registers", rewards="end"))
    for p, depth in (("small", 20), ("odd", 12)):
        out.append(Task(f"qtable_model.{p}", "bmc", depth,
                        functools.partial(QTableModelHarness, PARAMS[p]), params=p,
                        script="memory_map\nopt -fast", cost=12,
                        what="the register model of the Q-table the q_* proofs use answers "
                             "as the memory does (bounded; the memory mapped to flip-flops "
                             "by Yosys)"))
    out.append(Task("q_above_load_reached.small", "cover", 16,
                    _harness("small", ["q_range"], qtable="registers", rewards="end",
                             receivers="ready", script=SCRIPT_Q),
                    params="small", what="a TD write above q_load is reached (scripted)"))

    out.append(_prove("rules", "the stream, transfer, control and counter properties in "
                      "one proof (the quick tier's: one elaboration and one solver run "
                      "instead of four)", "small",
                      ["stream", "transfers", "control", "counters"]))

    what = ("error rises exactly on the clock after a bad state was offered or the clear "
            "ended with a bad learner or seed, with that code; it stays; obs.ready is low "
            "under it and for a bad state")
    out += [_prove("error", what, p, ["error"]) for p in sets]
    out.append(Task("error_reached.odd", "cover", 10, _harness("odd", ["error"]),
                    params="odd", what="a state error and a seed error are reached"))

    out.append(Task("events_rp.small", "cover", 60,
                    _harness("small", ["covers"], receivers="ready", script=SCRIPT_RP,
                             events=("detect", "load", "accept", "reject", "add",
                                     "eliminate")),
                    params="small", cost=120,
                    what="the RP events detect, load, accept, reject, add, eliminate are "
                         "reached (scripted sender)"))
    out.append(Task("events_ppc.small", "cover", 20,
                    _harness("small", ["covers"], receivers="ready", script=SCRIPT_PPC,
                             events=("detect", "ppc")),
                    params="small", what="detect and PPC are reached (scripted sender)"))
    out.append(Task("detect_reached.small", "cover", 12,
                    _harness("small", ["covers"], events=("detect",)), params="small",
                    what="a detection is reached with the environment free"))

    out.append(Task("broken.valid_withdrawn.small", "bmc", 12,
                    _harness("small", ["stream"], broken="valid_withdrawn"), params="small",
                    expect="fail",
                    what="deliberately broken core (an action refused once is withdrawn "
                         "for a clock): the stream proof must fail with a counterexample"))
    out.append(Task("broken.valid_waits_ready.small", "structural", 0,
                    functools.partial(BrokenCore, PARAMS["small"], "valid_waits_ready"),
                    params="small", expect="fail",
                    what="deliberately broken core (action.valid dropped while "
                         "action.ready is low): the structural check must find the path",
                    analyse=functools.partial(cone.independent,
                                              outputs=("action__valid", "trace__valid"),
                                              inputs=("action__ready", "trace__ready"))))
    return out


QUICK = ("rules.small", "valid_not_from_ready.small", "action_payload_from_registers.small",
         "response.small", "error.odd", "broken.valid_withdrawn.small",
         "broken.valid_waits_ready.small")


def quick_tasks():
    """The quick subset (``--quick``, run by ``make test``): the small parameter set, the
    stream, transfer, control and counter groups in one proof, the structural checks, the
    response bound, the error's timing (on the odd set, whose grid has states outside it)
    and both broken variants. The Q range and the covers are left to ``make formal``."""
    chosen = {t.name: t for t in tasks() if t.name in QUICK}
    missing = set(QUICK) - set(chosen)
    assert not missing, missing
    return [chosen[name] for name in QUICK]
