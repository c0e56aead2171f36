"""Benchmark of the Monte-Carlo study's engines: runs per minute on the local pool and on Ray, 1 and 2 workers.

The same trials (the study's own, at rho 1.0, every method) go through each engine; each line gives the
runs per minute, the ratio to the reference run (the local engine with one worker) and, for Ray, the time
its start took (paid once per study, not per run). From the per-CPU rate, the time a 10,000-run sweep
takes on N cluster nodes of 16 CPUs each. Run through scripts/bench_study (sets up .venv).
"""

from __future__ import annotations

import argparse
import os
import time

from lrm_nav.study.engines import Task, make_engine
from lrm_nav.study.runner import load_study
from lrm_nav.study.trials import make_trials
from lrm_nav.sim.world_files import load_layout

SWEEP_RUNS = 10_000
NODE_CPUS = 16


def measure(engine_name: str, workers: int, tasks) -> tuple[float, float, int]:
    """(wall seconds of the runs, seconds to start the engine, runs done) for ``tasks`` on one engine."""
    start = time.monotonic()
    engine = make_engine(engine_name, workers)
    started = time.monotonic()
    runs = 0
    try:
        for finished in engine.run(tasks):
            runs += len(finished.records)
    finally:
        engine.close()
    return time.monotonic() - started, started - start, runs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=8, help="trials per measurement, each with every method")
    parser.add_argument("--engines", nargs="+", default=["local", "ray"])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    study = load_study(None)
    trials = make_trials(args.trials, [1.0], study.seed, load_layout())
    tasks = [Task(trial, tuple(study.methods), study) for trial in trials]
    print(f"study throughput: {len(tasks)} trials x {len(study.methods)} methods at rho 1.0, "
          f"{os.cpu_count()} cores here")
    reference = None
    per_cpu = {}
    for engine in args.engines:
        for workers in args.workers:
            wall, startup, runs = measure(engine, workers, tasks)
            rate = 60.0 * runs / wall
            reference = reference or rate
            per_cpu[(engine, workers)] = rate / workers
            print(f"  {engine:5s} engine, {workers} worker(s): {runs} runs in {wall:6.1f} s = {rate:6.1f} runs/min "
                  f"(x{rate / reference:.2f} the local 1-worker reference; engine start {startup:.1f} s)")
    best = max(per_cpu.values())
    print(f"\n{SWEEP_RUNS} runs at the best per-CPU rate here ({best:.1f} runs/min per CPU), "
          f"on nodes of {NODE_CPUS} CPUs (one run per CPU, rate assumed to scale):")
    for nodes in (1, 4, 16, 64):
        minutes = SWEEP_RUNS / (best * NODE_CPUS * nodes)
        print(f"  {nodes:3d} node(s): {minutes:7.1f} min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
