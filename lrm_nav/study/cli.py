"""``scripts/montecarlo``: the paired Monte-Carlo study of the fusion methods (the paper's Table I).

Every (trial, method) pair is one run of ``lrm_nav.study.runner.run_trial`` on an engine (worker
processes here, or Ray); ``runs.csv`` gets a row as each run finishes (``--resume`` skips what is there),
then the reports of ``lrm_nav.study.report``. ``--set`` sweeps parameters (``lrm_nav.study.sweep``): a
folder and a Table I per setting.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lrm_nav.sim.world_files import load_layout
from lrm_nav.study.report import (FIELDS, _path_file, drawn_trials, read_runs, sweep_differences, write_path_plots,
                                  write_plots, write_summary, write_tables)
from lrm_nav.study.runner import METHODS, StudySettings, load_study, trial_answer
from lrm_nav.study.sweep import (POSE, POSE_MODES, check_setting, parse_sweep, setting_label, with_poses,
                                 with_setting)
from lrm_nav.study.trials import make_trials


@dataclass
class SettingRun:
    """One setting of the study (the shipped config, or one point of a sweep): where its results go, its
    runs still to do, its CPU time, and the open runs.csv its rows are appended to."""

    label: str
    setting: dict
    study: StudySettings
    folder: Path
    runs: int = 0  # runs to do now
    cpu_s: float = 0.0
    rows: list = field(default_factory=list)  # read back once every run is done
    _file: object = None
    _writer: object = None

    def open(self) -> None:
        path = self.folder / "runs.csv"
        new_file = not path.exists()
        if not new_file:
            with path.open(newline="") as f:
                header = next(csv.reader(f), None)
            if header is not None and header != FIELDS:
                # Rows appended under another header would be read back column-shifted.
                raise SystemExit(f"montecarlo: {path} has the columns of another version of the study; "
                                 "resume it with that version, or start a new --out")
            new_file = header is None
        self._file = path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=FIELDS, extrasaction="ignore")
        if new_file:
            self._writer.writeheader()

    def write(self, record: dict) -> None:
        path = record.pop("path", None)
        if path is not None:  # saved beside runs.csv, so a resumed study can still draw it
            np.save(_path_file(self.folder, record["rho"], record["index"], record["method"]), path)
        self._writer.writerow(record)

    def flush(self) -> None:
        self._file.flush()  # an interrupted study loses nothing

    def close(self) -> None:
        if self._file is not None:
            self._file.close()


def parse_args(argv):
    from lrm_nav.study.engines import ENGINES

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", help="the study's settings (default: the package's config/montecarlo.yaml)")
    parser.add_argument("--runs", type=int, help="runs per density (default: the config's, 50)")
    parser.add_argument("--densities", type=float, nargs="+", help="default: the config's, 1.0 1.5 2.0")
    parser.add_argument("--methods", nargs="+", choices=list(METHODS), help="default: the config's, all four")
    parser.add_argument("--engine", choices=ENGINES, default="local",
                        help="local: worker processes here (default); ray: Ray tasks (--address)")
    parser.add_argument("--address", help="with --engine ray: a running Ray cluster's address, or auto; "
                                          "none: a local Ray with --workers CPUs")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--pose", nargs="+", choices=list(POSE_MODES),
                        help="where the stack's pose comes from: ideal (the truth, as the paper ran it), drift "
                             "(drifting odometry, no localiser), localized (drifting odometry held by the "
                             "localiser); several: a Table I each, paired (default: the config's)")
    parser.add_argument("--set", action="append", metavar="NODE.PARAMETER=V1,V2,...",
                        help="sweep a parameter of the shipped config (repeat for a grid): a table per setting")
    parser.add_argument("--seed", type=int, help="seed of the trials (default: the config's, 0)")
    parser.add_argument("--out", default="out/montecarlo")
    parser.add_argument("--resume", action="store_true", help="keep runs.csv and skip the runs it has")
    parser.add_argument("--quick", action="store_true", help="5 runs per density")
    parser.add_argument("--max-time", type=float, default=0.0, help="cap each run's simulated time (s)")
    return parser, parser.parse_args(argv)


def plan_settings(grid, base_study: StudySettings, top: Path, trials, args) -> tuple[list, list]:
    """(settings, tasks): a SettingRun per setting of ``grid`` (one setting: its results in ``top``; a
    sweep: a folder per setting, named by it), and the engine's tasks for the runs not yet in runs.csv."""
    from lrm_nav.study.engines import Task

    drawn = {(t.rho, t.index) for t in drawn_trials(trials)}
    settings, tasks = [], []
    several_poses = len({setting.get(POSE) for setting in grid}) > 1
    for tag, setting in enumerate(grid):
        label = setting_label(setting, pose=several_poses)
        run = SettingRun(label, setting, with_setting(base_study, setting), top if len(grid) == 1 else top / label)
        run.folder.mkdir(parents=True, exist_ok=True)
        csv_path = run.folder / "runs.csv"
        if not args.resume:
            csv_path.unlink(missing_ok=True)
            for old in (run.folder / "paths").glob("*.npy"):
                old.unlink()
        (run.folder / "paths").mkdir(exist_ok=True)
        # A run is done when its row is for the same world (a changed answer rule can redraw a trial's world).
        done = {(r["method"], r["rho"], r["index"], r["world_seed"]) for r in read_runs(csv_path)}
        for trial in trials:
            todo = tuple(m for m in args.methods if (m, trial.rho, trial.index, trial.world_seed) not in done)
            if todo:
                keep = todo if (trial.rho, trial.index) in drawn else ()
                tasks.append(Task(trial, todo, run.study, args.max_time, keep, tag))
                run.runs += len(todo)
        settings.append(run)
    return settings, tasks


def run_tasks(engine, tasks, settings) -> None:
    """Run ``tasks`` on ``engine``, each record appended to its setting's runs.csv as it finishes."""
    for run in settings:
        run.open()
    failures = 0
    bar = tqdm(total=sum(r.runs for r in settings), unit="run", desc=f"study ({engine.name})", dynamic_ncols=True,
               file=sys.stderr)
    try:
        for finished in engine.run(tasks):
            run = settings[finished.tag]
            run.cpu_s += finished.cpu_s
            for record in finished.records:
                run.write(record)
                failures += not record["success"]
                bar.set_postfix(failed=failures)
                bar.update()
            run.flush()
    finally:
        bar.close()
        for run in settings:
            run.close()


def write_reports(settings, top: Path, trials, args, base_study, description: dict, runs: int, wall: float) -> None:
    """Each setting's tables, plots and summary.json; for a sweep, sweep.md and the sweep's summary too."""
    for run in settings:
        run.rows = [r for r in read_runs(run.folder / "runs.csv")
                    if r["method"] in args.methods and r["rho"] in args.densities]
        write_tables(run.folder, run.rows, args.densities, args.methods)
        write_plots(run.folder, run.rows, args.densities, args.methods)
        write_path_plots(run.folder, trials, args.methods, with_setting(base_study, run.setting))
        write_summary(run.folder / "summary.json", [run.label], [run.setting], args, description, runs, [run.rows],
                      wall, run.cpu_s, run.runs, trials)
    if len(settings) > 1:
        labels = [r.label for r in settings]
        lines = [f"# Sweep: {len(settings)} settings x {len(trials)} trials x {len(args.methods)} methods", "",
                 "Each setting's Table I is in its folder:", ""]
        lines += [f"- `{r.folder.name}/table.md`: {r.label}" for r in settings]
        lines += [""] + sweep_differences([r.rows for r in settings], labels, args.densities, args.methods)
        (top / "sweep.md").write_text("\n".join(lines) + "\n")
        write_summary(top / "summary.json", labels, [r.setting for r in settings], args, description, runs,
                      [r.rows for r in settings], wall, sum(r.cpu_s for r in settings),
                      sum(r.runs for r in settings), trials)


def main(argv=None) -> int:
    from lrm_nav.study.engines import make_engine

    parser, args = parse_args(argv)
    try:
        base_study = load_study(args.config)
        grid = with_poses(parse_sweep(args.set), args.pose or base_study.poses)
        for setting in grid:
            check_setting(setting)
    except ValueError as err:
        parser.error(str(err))
    runs = 5 if args.quick else (args.runs or base_study.runs)
    args.densities = args.densities or list(base_study.densities)
    args.methods = args.methods or list(base_study.methods)
    args.seed = base_study.seed if args.seed is None else args.seed
    top = Path(args.out)
    top.mkdir(parents=True, exist_ok=True)
    trials = make_trials(runs, args.densities, args.seed, load_layout(), answer=trial_answer)
    settings, tasks = plan_settings(grid, base_study, top, trials, args)
    try:
        engine = make_engine(args.engine, args.workers, args.address)
    except (RuntimeError, ValueError) as err:
        parser.error(str(err))
    start = time.monotonic()
    try:
        run_tasks(engine, tasks, settings)
    finally:
        description = engine.describe()
        engine.close()
    wall = time.monotonic() - start
    write_reports(settings, top, trials, args, base_study, description, runs, wall)
    print((top / ("sweep.md" if len(settings) > 1 else "table.md")).read_text())
    print(f"montecarlo: {sum(r.runs for r in settings)} runs in {wall:.0f} s on {args.engine}; wrote "
          f"{', '.join(str(r.folder) for r in settings)} (runs.csv, table.md, table.csv, metrics.png, summary.json)"
          f"{' and ' + str(top / 'sweep.md') if len(settings) > 1 else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
