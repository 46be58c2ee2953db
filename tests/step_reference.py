"""What both step datapaths (hdl.step.StepDatapath and hdl.decision.Decision) are held to,
and the parameter sets they are run with: the TD update of the previous decision's entry
(FixedArith.update) and the decision (select_action) on the row as that update leaves it."""

from model.learner import select_action
from model.params import Params

PARAMS = {
    "default": Params(),
    "eps2_q16": Params(eps_bits=2, epsilon=0.25, q_width=16, q_frac=14),
    "floor": Params(rounding="floor", alpha=0.25, gamma=0.75),
}


def step_reference(arith, params, row, draw, hit, prev_action, prev_q, reward, end):
    """``(q_new, written-back row, action)`` for one step."""
    q_new = arith.update(prev_q, reward, max(row), end)
    back = list(row)
    if hit:
        back[prev_action] = q_new
    return q_new, back, select_action(back, draw, params.epsilon_count)
