"""Where the study's runs execute: worker processes on this machine (``local``, the default, no Ray
needed) or Ray tasks on a local or remote Ray cluster (``ray``). Either way one task is one trial with
all its methods (a worker builds the trial's world once), and records come back as tasks finish; the
same trials give the same records whatever the engine.

A worker imports only what a run needs: the study runner, the core and the simulation, never rclpy.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

ENGINES = ("local", "ray")


@dataclass(frozen=True)
class Task:
    """One trial, the methods still to run on it, and which of them keep their driven path."""

    trial: object  # study.trials.Trial
    methods: tuple
    study: object  # study.runner.StudySettings
    max_time: float = 0.0
    keep_paths: tuple = ()  # the methods whose path comes back with the record
    tag: int = 0  # which of the study's settings (a sweep's) the task belongs to


@dataclass
class Finished:
    """What a task gives back: a record per method (with ``path`` where kept), and the CPU seconds spent."""

    records: list
    cpu_s: float
    tag: int = 0
    host: str = field(default_factory=lambda: os.uname().nodename)


def run_task(task: Task) -> Finished:
    """Every method of one trial, in order (the same in any engine)."""
    from lrm_nav.study.runner import run_trial

    start = time.process_time()
    records = [run_trial(task.trial, method, task.study, keep_path=method in task.keep_paths, max_time=task.max_time)
               for method in task.methods]
    return Finished(records, time.process_time() - start, task.tag)


def _single_threaded() -> None:
    # Each worker is one process on one core: library threads beside it would only contend for the cores.
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(name, "1")


class LocalEngine:
    """A pool of ``workers`` spawned processes on this machine."""

    name = "local"

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))

    def describe(self) -> dict:
        return {"engine": self.name, "workers": self.workers}

    def run(self, tasks):
        from multiprocessing import get_context

        _single_threaded()
        if not tasks:
            return
        with get_context("spawn").Pool(self.workers) as pool:
            yield from pool.imap_unordered(run_task, tasks)

    def close(self) -> None:
        pass


class RayEngine:
    """One Ray task per trial (1 CPU each) on the cluster at ``address`` ('auto': the one this machine
    belongs to; None: a local Ray started here with ``workers`` CPUs)."""

    name = "ray"

    def __init__(self, address: str | None, workers: int):
        try:
            import ray
        except ImportError as err:
            raise RuntimeError("--engine ray needs Ray (pip install -r requirements.txt): " + str(err)) from None
        self.ray = ray
        self.address = address
        _single_threaded()
        env = {"env_vars": {n: "1" for n in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                             "NUMBA_NUM_THREADS")}}
        if address:
            ray.init(address=address, runtime_env=env, logging_level="ERROR", log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, int(workers)), include_dashboard=False, runtime_env=env,
                     object_store_memory=256 * 1024 * 1024, logging_level="ERROR", log_to_driver=False)
        self.cpus = int(ray.cluster_resources().get("CPU", 0))
        self._remote = ray.remote(num_cpus=1, max_retries=2)(run_task)

    def describe(self) -> dict:
        return {"engine": self.name, "address": self.address or "local", "cluster_cpus": self.cpus}

    def run(self, tasks):
        pending = [self._remote.remote(task) for task in tasks]
        while pending:
            done, pending = self.ray.wait(pending, num_returns=1)
            for ref in done:
                yield self.ray.get(ref)

    def close(self) -> None:
        self.ray.shutdown()


def make_engine(name: str, workers: int, address: str | None = None):
    if name == "local":
        if address:
            raise ValueError("--address is for --engine ray")
        return LocalEngine(workers)
    if name == "ray":
        return RayEngine(address, workers)
    raise ValueError(f"unknown engine {name!r}; expected one of {', '.join(ENGINES)}")
