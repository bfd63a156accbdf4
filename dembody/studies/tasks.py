"""Independent study tasks on a Dask scheduler: a local cluster of worker processes by default, or an
existing scheduler by address (the calibration sweeps and `dembody elevator scoop --all`).

`connect` starts or reaches the scheduler; `TaskBar` is the progress bar of a batch of tasks. Each
caller writes its own results as they arrive (atomically), so a batch started again skips what is done.
"""

from __future__ import annotations

import os

#: Worker processes run one thread each: Numba, OpenMP and BLAS inherit these.
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}


class SchedulerError(RuntimeError):
    """The scheduler given by address does not answer."""


def connect(scheduler: str | None, workers: int, timeout: float, env: dict | None = None):
    """(client, cluster): a Client of the scheduler at `scheduler` (tcp://host:port; cluster None), or
    of a new LocalCluster of `workers` processes x 1 thread with `env` (default `WORKER_ENV`) set in
    the workers. timeout [s]: how long to wait for an existing scheduler (SchedulerError after it)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=timeout), None
        except (OSError, TimeoutError) as err:
            raise SchedulerError(f"scheduler {scheduler!r} did not answer within {timeout:g} s "
                                 f"({err.__class__.__name__}); start one with `dask scheduler` and workers with "
                                 "`dask worker ADDRESS --nthreads 1`, or leave --scheduler out for a local "
                                 "cluster") from None
    env = dict(WORKER_ENV if env is None else env)
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)  # inherited by the worker processes
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               env=env)
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return Client(cluster), cluster


class TaskBar:
    """Rich progress bar of a batch of tasks (or nothing when `show` is false): `total` tasks of which
    `done` are finished already; `advance(name)` after each."""

    def __init__(self, show: bool, total: int, done: int, title: str) -> None:
        self.show = show
        self.total, self.done, self.title = total, done, title
        self._progress = None

    def __enter__(self):
        if self.show:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self._progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                      TimeElapsedColumn(), TextColumn("{task.fields[last]}"))
            self._progress.__enter__()
            self._task = self._progress.add_task(self.title, total=self.total, completed=self.done, last="")
        return self

    def advance(self, name: str) -> None:
        """One more task finished (`name` shown beside the bar)."""
        if self._progress is not None:
            self._progress.update(self._task, advance=1, last=name)

    def __exit__(self, *exc):
        if self._progress is not None:
            self._progress.__exit__(*exc)
        return False
