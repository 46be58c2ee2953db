"""Scale-out of the sweeps on Dask (``dask.distributed``): a scheduler session
(:mod:`.scheduler`) and the runs of seeded tasks on it (:mod:`.tasks`); local processes stay
the default."""

from .scheduler import LOCAL, active, check_address, parts, session, where
from .tasks import pool, run_tasks

__all__ = ["LOCAL", "active", "check_address", "parts", "session", "where", "pool",
           "run_tasks"]
