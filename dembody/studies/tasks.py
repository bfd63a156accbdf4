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


def run_tasks(tasks: dict, function, scheduler: str | None, workers: int, timeout: float, progress: bool,
              title: str, total: int | None = None, key_prefix: str = "task") -> tuple[dict, dict]:
    """Run `function(*args)` for each `tasks[label] = args` as an independent Dask task (a local
    cluster of `workers` processes, or the scheduler at `scheduler`), with a progress bar of
    `total` (default: the task count; the finished ones before it count as done). Returns
    (results by label, failures by label as 'Type: message'): one failed task does not stop the others."""
    results, failed = {}, {}
    total = len(tasks) if total is None else total
    with TaskBar(progress, total, total - len(tasks), title) as bar:
        if not tasks:
            return results, failed
        client, cluster = connect(scheduler, workers, timeout)
        try:
            from dask.distributed import as_completed
            futures = {client.submit(function, *args, key=f"{key_prefix}-{label}", pure=False): label
                       for label, args in tasks.items()}
            for fut in as_completed(list(futures)):
                label = futures[fut]
                try:
                    results[label] = fut.result()
                except Exception as err:  # noqa: BLE001 - one failed task is reported, the others go on
                    failed[label] = f"{type(err).__name__}: {err}"
                bar.advance(label)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return results, failed
