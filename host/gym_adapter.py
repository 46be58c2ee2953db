"""A Gymnasium environment drives the core over the link (the world on the host).

The environment must have discrete observations that fit the core's grid
(``Discrete(n)``, ``n <= params.n_states``) and four discrete actions (``Discrete(4)``, the
core's two action bits). Each step, the core's action goes to the environment; the
observation that comes back goes to the core with reward ``> 0`` as 1 and the trial's end
(terminated or truncated). The core's contract has the observation that ends a trial be
the next trial's start: after an end the environment is reset (unless it is continuing,
as :class:`model.gym_env.SixMazeEnv` is, whose ending step already returns the start).
"""

from model.params import ParamError

__all__ = ["check_env", "drive"]


def check_env(env, params):
    """Refuse, with a :class:`ParamError` naming it, an environment the core cannot take."""
    from gymnasium import spaces
    obs, act = env.observation_space, env.action_space
    if not isinstance(obs, spaces.Discrete) or obs.start != 0 or obs.n > params.n_states:
        raise ParamError(f"observation space {obs}: must be Discrete(n) with n <= "
                         f"{params.n_states} (the core's states)")
    if not isinstance(act, spaces.Discrete) or act.start != 0 or act.n != 4:
        raise ParamError(f"action space {act}: must be Discrete(4) (the core's actions)")


def drive(env, link, steps, continuing=False, seed=None, on_step=None):
    """Run ``steps`` core steps of ``env`` over ``link`` (a :class:`host.link.Link` to a
    chip with the world on the host, configured and reset). Returns ``(total reward,
    trials ended, records)``."""
    check_env(env, link.params)
    obs, _ = env.reset(seed=seed)
    reward, end = 0, False
    total, trials, records = 0.0, 0, []
    for _ in range(steps):
        action, record = link.step(int(obs), reward > 0, end)
        records.append(record)
        if on_step:
            on_step(action, record)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        end = bool(terminated or truncated)
        if end:
            trials += 1
            if not continuing:
                obs, _ = env.reset()
    return total, trials, records
