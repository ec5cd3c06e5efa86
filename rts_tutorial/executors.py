"""Where the work fans out: local worker processes (the default) or a Ray cluster.

The grids' cells (and any other list of independent jobs) go through :func:`map_ordered`, which
returns the results in the order of the jobs whatever runs them, so everything computed from them
(pooled returns, bootstrap CIs) is the same with 1 worker, 8 workers or a cluster.

- ``local``: ``workers`` processes forked from this one (``workers=1``: in this process).
- ``ray``: one Ray task per job (``num_cpus=1``), on the cluster Ray's own address resolution finds
  (``RAY_ADDRESS``, or a local instance it starts; or one already ``ray.init``-ed by the caller).
  Every job runs with one BLAS thread (``threadpoolctl``), locally and on Ray, whatever the parent
  process had, because the thread count changes the digits (``docs/numbers.md``). Ray is installed with the
  project (``environment.txt``); it is imported only when asked for.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from rts_tutorial.errors import bad_value

__all__ = ["EXECUTORS", "FanOut", "ONE_PROCESS", "map_ordered", "check_executor", "ray_runtime_env"]

#: The executors :func:`map_ordered` knows.
EXECUTORS: tuple[str, ...] = ("local", "ray")
#: The environment every Ray worker gets: one BLAS / OpenMP thread (the local workers' setting).
RAY_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

_LIMITED = False  # whether this process is limited to one thread already (a worker of ours)
T = TypeVar("T")
R = TypeVar("R")


def check_executor(executor: str) -> str:
    """``executor`` if it is one of :data:`EXECUTORS`, else a clear error naming ``executor``.

    :param executor: ``local`` or ``ray``.
    """
    if executor not in EXECUTORS:
        raise bad_value("executor", executor, f"one of {list(EXECUTORS)}")
    return executor


def _one_thread() -> None:
    """Limit this process to one BLAS / OpenMP thread (a worker of ours: never restored)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _single_threaded(job: tuple[Callable[[T], R], T]) -> R:
    """Run one job with one BLAS thread, whatever the worker's parent had (the thread count changes digits)."""
    global _LIMITED
    if not _LIMITED:  # once per process: the limit costs tens of milliseconds to set
        _one_thread()
        _LIMITED = True
    fn, item = job
    return fn(item)


def ray_runtime_env() -> dict[str, Any]:
    """The Ray workers' environment: one thread each, and this process's kernel choices (``OPENBLAS_CORETYPE`` ...)."""
    import os

    from rts_tutorial.numerics import KERNEL_VARIABLES

    kernels = {k: os.environ[k] for k in KERNEL_VARIABLES if k in os.environ}
    return {"env_vars": {**RAY_WORKER_ENV, **kernels}}


def _ray_map(fn: Callable[[T], R], items: Sequence[T], bar: Any) -> list[R]:
    import ray

    if not ray.is_initialized():
        ray.init(runtime_env=ray_runtime_env(), include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1)(_single_threaded)
    refs = [task.remote((fn, item)) for item in items]
    out = []
    for ref in refs:  # in the order of the jobs, as they complete in order
        out.append(ray.get(ref))
        bar.update(1)
    return out


def map_ordered(
    fn: Callable[[T], R],
    items: Sequence[T],
    workers: int = 2,
    executor: str = "local",
    progress: bool = True,
    desc: str = "jobs",
) -> list[R]:
    """``[fn(x) for x in items]``, fanned out, in the order of ``items``.

    :param fn: a module-level function (it is pickled to the workers).
    :param items: the jobs (picklable).
    :param workers: local worker processes (``executor="local"`` only; 1: in this process).
    :param executor: ``local`` or ``ray`` (see the module docstring).
    :param progress: show a tqdm bar (unless the environment sets ``TQDM_DISABLE``, as
        ``tools/execute_notebooks.sh`` does: tqdm's notebook bar ignores that variable, so it is read here).
    :param desc: the bar's label.
    """
    from tqdm.auto import tqdm

    check_executor(executor)
    quiet = os.environ.get("TQDM_DISABLE", "").lower() not in ("", "0", "false")
    bar_kw = {"desc": desc, "disable": not progress or quiet}
    if executor == "ray":
        with tqdm(total=len(items), **bar_kw) as bar:
            return _ray_map(fn, items, bar)
    if workers <= 1:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):  # the caller's own process: restored afterwards
            return [fn(x) for x in tqdm(items, **bar_kw)]
    with mp.get_context("fork").Pool(workers, initializer=_one_thread) as pool:
        return list(tqdm(pool.imap(fn, items), total=len(items), **bar_kw))


@dataclass(frozen=True)
class FanOut:
    """How a command's independent jobs fan out (what its ``--workers`` and ``--executor`` say).

    :param workers: local worker processes (1: in this process).
    :param executor: ``local`` or ``ray``.
    :param progress: show a tqdm bar.
    """

    workers: int = 1
    executor: str = "local"
    progress: bool = True

    def map(self, fn: Callable[[T], R], items: Sequence[T], desc: str = "jobs") -> list[R]:
        """:func:`map_ordered` with these settings.

        :param fn: a module-level function.
        :param items: the jobs.
        :param desc: the bar's label.
        """
        return map_ordered(fn, items, self.workers, self.executor, self.progress, desc)


#: Every job in this process, with progress bars (a library function's default fan-out).
ONE_PROCESS = FanOut()
