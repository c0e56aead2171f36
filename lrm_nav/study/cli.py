"""``scripts/montecarlo``: the paired Monte-Carlo study of the fusion methods (the paper's Table I).

Every (trial, method) pair is one run of ``lrm_nav.study.runner.run_trial`` in a worker process;
``runs.csv`` gets a row as each run finishes (``--resume`` skips what is there), then ``table.md`` /
``table.csv`` in the layout of Table I, paired comparisons of Noisy-OR against each method with
bootstrap confidence intervals, and PNG plots.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lrm_nav.study.runner import METHODS, StudySettings, load_study, trial_answer
from lrm_nav.study.trials import RunOutcome, make_trials
from lrm_nav.sim.world_files import load_layout

FIELDS = ["index", "rho", "world_seed", "profile", "method", "outcome", "success", "path_m", "shortest_m", "spl",
          "clearance_m", "collisions", "collided", "high_risk_entry", "peak_risk", "time_s", "structure_contacts",
          "person_contacts", "contacts_chair_into_person", "contacts_person_into_chair", "recoveries",
          "safety_interventions", "accel_peak", "accel_p95", "jerk_peak", "jerk_p95", "goal_reachable",
          "route_peak_risk", "redraws", "reason"]
LABELS = {"none": "No risk", "noisy_or": "Noisy-OR", "max": "Max", "log_odds": "Log-odds"}


def _table_order(methods) -> list:
    """``methods`` in Table I's column order: the baseline first."""
    return [m for m in ("none", "noisy_or", "max", "log_odds") if m in methods]


# The worlds drawn with every method's path over the ground truth: one per density, a different mission
# profile each (trial i runs profile i % 3).
DRAWN_INDICES = (0, 1, 2)


def drawn_trials(trials) -> list:
    """The trials whose paths are kept and drawn: trial DRAWN_INDICES[j] of the j-th density."""
    densities = sorted({t.rho for t in trials})
    runs = max((t.index for t in trials), default=-1) + 1
    picks = {(rho, min(DRAWN_INDICES[j % len(DRAWN_INDICES)], runs - 1)) for j, rho in enumerate(densities)}
    return [t for t in trials if (t.rho, t.index) in picks]


def _path_file(out: Path, rho: float, index: int, method: str) -> Path:
    return out / "paths" / f"rho{rho:g}_run{index}_{method}.npy"


def read_runs(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        for key in ("index", "world_seed", "success", "collisions", "collided", "high_risk_entry",
                    "structure_contacts", "person_contacts", "contacts_chair_into_person",
                    "contacts_person_into_chair", "recoveries", "safety_interventions"):
            row[key] = int(row.get(key) or 0)
        for key in ("rho", "path_m", "shortest_m", "spl", "clearance_m", "peak_risk", "time_s"):
            row[key] = float(row[key])
        for key in ("accel_peak", "accel_p95", "jerk_peak", "jerk_p95"):
            row[key] = float(row.get(key) or 0.0)
        row["goal_reachable"] = int(row.get("goal_reachable") or 1)
        row["redraws"] = int(row.get("redraws") or 0)
        row["route_peak_risk"] = float(row["route_peak_risk"]) if row.get("route_peak_risk") else None
    return rows


def _mean_std(values) -> str:
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return "—"
    return f"{values.mean():.2f} ± {values.std():.2f}"


# Table I's metrics: (name, per-run values of a method's runs at one density, whether it is a rate in %).
METRICS = (
    ("SPL", lambda runs: [r["spl"] for r in runs], False),
    ("Obstacle clearance (m)", lambda runs: [r["clearance_m"] for r in runs], False),
    ("Collision Rate (%)", lambda runs: [100.0 * r["collided"] for r in runs], True),
    ("Collisions", lambda runs: [r["collisions"] for r in runs if r["collided"]], False),
    ("High-Risk Zone Entry Rate (%)", lambda runs: [100.0 * r["high_risk_entry"] for r in runs], True),
    ("Conditional Peak Risk", lambda runs: [r["peak_risk"] for r in runs if r["high_risk_entry"]], False),
)


def _runs(rows, method, rho) -> list[dict]:
    return [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]


def summarise(rows: list[dict], densities, methods) -> tuple[list[list[str]], dict]:
    """Table I: per metric and density, one cell per method; and the numbers behind it."""
    order = _table_order(methods)
    table, numbers = [], {}
    for name, values, rate in METRICS:
        for rho in densities:
            line = [name, f"{rho:g}"]
            for method in order:
                vals = values(_runs(rows, method, rho))
                v = float(np.mean(vals)) if len(vals) else float("nan")
                numbers[(name, rho, method)] = v
                line.append(f"{v:.1f}" if rate else _mean_std(vals))
            table.append(line)
    return table, numbers


def bootstrap_interval(values, resamples=2000, bootstrap_seed=0) -> tuple[float, float]:
    """95% bootstrap interval of the mean of ``values`` (NaN, NaN when there are none)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return float("nan"), float("nan")
    boots = np.random.default_rng(bootstrap_seed).choice(values, size=(resamples, values.size),
                                                         replace=True).mean(axis=1)
    lo, hi = np.percentile(boots, [2.5, 97.5])
    return float(lo), float(hi)


def paired(rows: list[dict], densities, methods, reference="noisy_or", resamples=2000, bootstrap_seed=0) -> list[list[str]]:
    """Per density and method: mean per-run difference (reference - method) of SPL, clearance, collisions
    and peak risk over the same trials, with a 95% bootstrap confidence interval."""
    out = []
    by_key = {(r["method"], r["rho"], r["index"]): r for r in rows}
    for rho in densities:
        for method in methods:
            if method == reference:
                continue
            line = [f"{rho:g}", LABELS.get(method, method)]
            for key in ("spl", "clearance_m", "collisions", "peak_risk"):
                # In trial order, so the bootstrap does not depend on the order runs finished in.
                diffs = [by_key[(reference, rho, i)][key] - by_key[(method, rho, i)][key]
                         for (m, r, i) in sorted(by_key) if m == method and r == rho and (reference, rho, i) in by_key]
                if not diffs:
                    line.append("—")
                    continue
                lo, hi = bootstrap_interval(diffs, resamples, bootstrap_seed)
                line.append(f"{np.mean(diffs):+.3f} [{lo:+.3f}, {hi:+.3f}]")
            out.append(line)
    return out


def write_tables(out: Path, rows, densities, methods) -> None:
    table, _ = summarise(rows, densities, methods)
    order = _table_order(methods)
    header = ["Metric", "rho"] + [LABELS.get(m, m) for m in order]
    with (out / "table.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(table)
    counts = {m: sum(1 for r in rows if r["method"] == m) for m in order}
    lines = [f"# Monte-Carlo study: {len(rows)} runs ({', '.join(f'{LABELS[m]} {n}' for m, n in counts.items())})",
             "", "Mean ± std over runs. Collisions: over runs with at least one contact; conditional peak risk:",
             "over runs with a high-risk zone entry (ground-truth risk above 0.3 on the chair's path).", "",
             "| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(line) + " |" for line in table]
    lines += ["", "## Paired comparison: Noisy-OR minus each method, per run (95% bootstrap CI)", "",
              "| rho | vs | SPL | clearance (m) | collisions | peak risk |", "| --- | --- | --- | --- | --- | --- |"]
    lines += ["| " + " | ".join(line) + " |" for line in paired(rows, densities, methods)]
    lines += ["", "## Beyond the paper: contacts, recoveries and outcomes", "",
              "Contact events summed over all runs, by what was hit and, for people, who moved into whom (the",
              "chair moving into a person, or a person walking into the chair while it was stopped or slower);",
              "recoveries begun (each a wait, back-up, turn and replan) summed; runs by outcome.", "",
              "| rho | method | runs | structure contacts | chair into person | person into chair "
              "| recoveries | reached | timeout | stuck | aborted |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for rho in densities:
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            if not runs:
                continue
            sums = [sum(int(r.get(key, 0)) for r in runs) for key in
                    ("structure_contacts", "contacts_chair_into_person", "contacts_person_into_chair", "recoveries")]
            outcomes = [sum(1 for r in runs if r["outcome"] == o.value) for o in RunOutcome]
            lines.append(f"| {rho:g} | {LABELS.get(method, method)} | {len(runs)} | "
                         + " | ".join(str(v) for v in sums + outcomes) + " |")
    lines += ["", "## Ride comfort and the safety monitor", "",
              "Forward acceleration and jerk of the chair at the control rate, each run's peak and 95th "
              "percentile, averaged over the runs; cycles whose command the safety monitor changed, summed.", "",
              "| rho | method | peak accel (m/s^2) | p95 accel | peak jerk (m/s^3) | p95 jerk | safety interventions |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for rho in densities:
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            if runs:
                means = [np.mean([float(r.get(k) or 0.0) for r in runs]) for k in
                         ("accel_peak", "accel_p95", "jerk_peak", "jerk_p95")]
                lines.append(f"| {rho:g} | {LABELS.get(method, method)} | "
                             + " | ".join(f"{m:.2f}" for m in means)
                             + f" | {sum(int(r.get('safety_interventions') or 0) for r in runs)} |")
    failed = sorted((r for r in rows if not r["success"]), key=lambda r: (r["rho"], r["index"], order.index(r["method"])))
    lines += ["", f"## Failed runs ({len(failed)} of {len(rows)}), each with the reason it ended on", ""]
    lines += [f"- rho {r['rho']:g} run {r['index']} ({r['profile']}), {LABELS.get(r['method'], r['method'])}: "
              f"{r['outcome']} after {r['time_s']:.0f} s, {r.get('reason') or 'no reason recorded'}; "
              + (f"goal reachable, least peak risk of a way {r['route_peak_risk']:.2f}"
                 if r.get("goal_reachable", 1) and r.get("route_peak_risk") is not None else
                 "goal reachable" if r.get("goal_reachable", 1) else "goal NOT reachable under the ground truth")
              for r in failed]
    (out / "table.md").write_text("\n".join(lines) + "\n")


def write_plots(out: Path, rows, densities, methods) -> None:
    """``metrics.png``: each metric by density and method, the mean with its 95% bootstrap interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    order = _table_order(methods)
    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5))
    width = 0.8 / max(len(order), 1)
    for ax, (name, values, _) in zip(axes.flat, METRICS):
        for j, method in enumerate(order):
            samples = [values(_runs(rows, method, rho)) for rho in densities]
            means = np.array([np.mean(v) if len(v) else np.nan for v in samples])
            intervals = np.array([bootstrap_interval(v) for v in samples]).reshape(-1, 2)
            errors = np.abs(np.stack([means - intervals[:, 0], intervals[:, 1] - means]))
            ax.bar(np.arange(len(densities)) + j * width, means, width, yerr=np.nan_to_num(errors), capsize=3,
                   label=LABELS.get(method, method))
        ax.set_xticks(np.arange(len(densities)) + width * (len(order) - 1) / 2)
        ax.set_xticklabels([f"rho {rho:g}" for rho in densities])
        ax.set_title(name)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(order))
    fig.suptitle("Mean per run, 95% bootstrap interval of the mean (no bar: no run to average)")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(out / "metrics.png", dpi=90)
    plt.close(fig)


def write_path_plots(out: Path, trials, methods, study: StudySettings) -> Path | None:
    """``paths.png``: each drawn world's ground-truth risk, tents and keep-outs, with every method's path
    from start to goal. Worlds whose paths are not all saved are left out; None when none are."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from lrm_nav.study.runner import trial_setting

    order = _table_order(methods)
    drawn = [t for t in drawn_trials(trials) if all(_path_file(out, t.rho, t.index, m).exists() for m in order)]
    if not drawn:
        return None
    fig, axes = plt.subplots(1, len(drawn), figsize=(6.0 * len(drawn) + 1.0, 4.6), squeeze=False,
                             layout="constrained")
    colours = {"none": "tab:red", "noisy_or": "tab:blue", "max": "tab:green", "log_odds": "tab:orange"}
    for ax, trial in zip(axes[0], drawn):
        setting = trial_setting(trial, study)
        world, site, truth = setting.world, setting.slope[1], setting.truth
        x0, y0 = site.origin_x, site.origin_y
        extent = (x0, x0 + site.width * site.resolution, y0, y0 + site.height * site.resolution)
        image = ax.imshow(truth / 100.0, origin="lower", extent=extent, cmap="Greys", vmin=0.0, vmax=1.0)
        for xmin, xmax, ymin, ymax in world.wall_boxes():
            ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, color="tab:purple"))
        for method in order:
            path = np.load(_path_file(out, trial.rho, trial.index, method))
            ax.plot(path[:, 0], path[:, 1], color=colours[method], lw=1.4, label=LABELS[method])
        ax.plot(*trial.start[:2], "k^", ms=8)
        ax.plot(*trial.goal, "k*", ms=11)
        ax.set_title(f"rho {trial.rho:g}, run {trial.index}: {trial.profile}")
        ax.set_aspect("equal")
    axes[0][0].legend(loc="upper left", fontsize=8)
    fig.colorbar(image, ax=list(axes[0]), shrink=0.8, label="ground-truth risk (tent walls purple)")
    path = out / "paths.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def parse_sweep(items) -> list[dict]:
    """``--set KEY=V1,V2,...`` (repeatable) as the grid of settings, each {(node, parameter): value}; one
    empty setting without any. Values are read as YAML scalars (0.1, 40, true, noisy_or)."""
    import itertools

    import yaml

    axes = []
    for item in items or ():
        key, sep, values = item.partition("=")
        node, dot, name = key.partition(".")
        if not sep or not dot or not name or not values:
            raise ValueError(f"--set takes NODE.PARAMETER=V1,V2,..., got {item!r}")
        axes.append([((node, name), yaml.safe_load(v)) for v in values.split(",")])
    return [dict(combo) for combo in itertools.product(*axes)] if axes else [{}]


def check_setting(setting: dict) -> None:
    """Every swept key must be a parameter of an executable the study runs (its settings class)."""
    from lrm_nav.core.settings import parameters
    from lrm_nav.executables import EXECUTABLES, settings_class

    for node, name in setting:
        if node not in EXECUTABLES:
            raise ValueError(f"--set {node}.{name}: no executable {node!r}; known: {', '.join(sorted(EXECUTABLES))}")
        known = {p.name for p in parameters(settings_class(node))}
        if name not in known:
            raise ValueError(f"--set {node}.{name}: {node} has no parameter {name!r}")


def setting_label(setting: dict) -> str:
    return ",".join(f"{node}.{name}={value}" for (node, name), value in setting.items()) or "shipped config"


def with_setting(study: StudySettings, setting: dict) -> StudySettings:
    """``study`` with the swept parameters over its own overrides."""
    import dataclasses

    from lrm_nav.study.runner import freeze_overrides

    overrides = study.override_map()
    for (node, name), value in setting.items():
        overrides.setdefault(node, {})[name] = value
    return dataclasses.replace(study, overrides=freeze_overrides(overrides))


def sweep_differences(settings_rows: list, labels: list, densities, methods, resamples=2000) -> list[str]:
    """Markdown: per setting after the first, method and density, the mean paired difference (this setting
    minus the first, over the same trials) of success, SPL, collisions and peak risk, 95% bootstrap CI."""
    lines = [f"## Paired differences: each setting minus the first ({labels[0]}), over the same trials", "",
             "| setting | rho | method | success | SPL | collisions | peak risk |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    base = {(r["method"], r["rho"], r["index"]): r for r in settings_rows[0]}
    for label, rows in zip(labels[1:], settings_rows[1:]):
        for rho in densities:
            for method in _table_order(methods):
                pairs = [(r, base[(r["method"], r["rho"], r["index"])]) for r in rows
                         if r["method"] == method and abs(r["rho"] - rho) < 1e-9
                         and (r["method"], r["rho"], r["index"]) in base]
                pairs.sort(key=lambda p: p[0]["index"])
                cells = []
                for key in ("success", "spl", "collisions", "peak_risk"):
                    diffs = [a[key] - b[key] for a, b in pairs]
                    if not diffs:
                        cells.append("—")
                        continue
                    lo, hi = bootstrap_interval(diffs, resamples)
                    cells.append(f"{np.mean(diffs):+.3f} [{lo:+.3f}, {hi:+.3f}]")
                lines.append(f"| {label} | {rho:g} | {LABELS.get(method, method)} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    from lrm_nav.study.engines import ENGINES, Task, make_engine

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
    parser.add_argument("--set", action="append", metavar="NODE.PARAMETER=V1,V2,...",
                        help="sweep a parameter of the shipped config (repeat for a grid): a table per setting")
    parser.add_argument("--seed", type=int, help="seed of the trials (default: the config's, 0)")
    parser.add_argument("--out", default="out/montecarlo")
    parser.add_argument("--resume", action="store_true", help="keep runs.csv and skip the runs it has")
    parser.add_argument("--quick", action="store_true", help="5 runs per density")
    parser.add_argument("--max-time", type=float, default=0.0, help="cap each run's simulated time (s)")
    args = parser.parse_args(argv)
    try:
        grid = parse_sweep(args.set)
        for setting in grid:
            check_setting(setting)
    except ValueError as err:
        parser.error(str(err))
    base_study = load_study(args.config)
    runs = 5 if args.quick else (args.runs or base_study.runs)
    args.densities = args.densities or list(base_study.densities)
    args.methods = args.methods or list(base_study.methods)
    args.seed = base_study.seed if args.seed is None else args.seed
    top = Path(args.out)
    top.mkdir(parents=True, exist_ok=True)
    trials = make_trials(runs, args.densities, args.seed, load_layout(), answer=trial_answer)
    drawn = {(t.rho, t.index) for t in drawn_trials(trials)}
    labels = [setting_label(s) for s in grid]
    # One setting: its results where they always were; a sweep: a folder per setting, named by it.
    folders = [top] if len(grid) == 1 else [top / label for label in labels]
    tasks, totals = [], []
    for tag, (setting, out) in enumerate(zip(grid, folders)):
        study = with_setting(base_study, setting)
        out.mkdir(parents=True, exist_ok=True)
        csv_path = out / "runs.csv"
        if not args.resume:
            csv_path.unlink(missing_ok=True)
            for old in (out / "paths").glob("*.npy"):
                old.unlink()
        (out / "paths").mkdir(exist_ok=True)
        done = {(r["method"], r["rho"], r["index"]) for r in read_runs(csv_path)}
        for trial in trials:
            todo = tuple(m for m in args.methods if (m, trial.rho, trial.index) not in done)
            if todo:
                keep = todo if (trial.rho, trial.index) in drawn else ()
                tasks.append(Task(trial, todo, study, args.max_time, keep, tag))
        totals.append(sum(len(t.methods) for t in tasks if t.tag == tag))
    try:
        engine = make_engine(args.engine, args.workers, args.address)
    except (RuntimeError, ValueError) as err:
        parser.error(str(err))
    start, cpu = time.monotonic(), [0.0] * len(grid)
    files, writers = [], []
    for out in folders:
        csv_path = out / "runs.csv"
        new_file = not csv_path.exists()
        f = csv_path.open("a", newline="")
        writer = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        if new_file:
            writer.writeheader()
        files.append(f)
        writers.append(writer)
    failures = 0
    bar = tqdm(total=sum(totals), unit="run", desc=f"study ({engine.name})", dynamic_ncols=True, file=sys.stderr)
    try:
        for finished in engine.run(tasks):
            cpu[finished.tag] += finished.cpu_s
            out = folders[finished.tag]
            for record in finished.records:
                path = record.pop("path", None)
                if path is not None:  # saved beside runs.csv, so a resumed study can still draw it
                    np.save(_path_file(out, record["rho"], record["index"], record["method"]), path)
                writers[finished.tag].writerow(record)
                failures += not record["success"]
                bar.set_postfix(failed=failures)
                bar.update()
            files[finished.tag].flush()  # an interrupted study loses nothing
    finally:
        bar.close()
        for f in files:
            f.close()
        description = engine.describe()
        engine.close()
    wall = time.monotonic() - start
    all_rows = []
    for tag, (setting, out) in enumerate(zip(grid, folders)):
        rows = [r for r in read_runs(out / "runs.csv") if r["method"] in args.methods and r["rho"] in args.densities]
        all_rows.append(rows)
        write_tables(out, rows, args.densities, args.methods)
        write_plots(out, rows, args.densities, args.methods)
        write_path_plots(out, trials, args.methods, with_setting(base_study, setting))
        write_summary(out / "summary.json", [labels[tag]], [setting], args, description, runs, [rows], wall,
                      cpu[tag], totals[tag], trials)
    if len(grid) > 1:
        lines = [f"# Sweep: {len(grid)} settings x {len(trials)} trials x {len(args.methods)} methods", "",
                 "Each setting's Table I is in its folder:", ""]
        lines += [f"- `{f.name}/table.md`: {label}" for f, label in zip(folders, labels)]
        lines += [""] + sweep_differences(all_rows, labels, args.densities, args.methods)
        (top / "sweep.md").write_text("\n".join(lines) + "\n")
        write_summary(top / "summary.json", labels, grid, args, description, runs, all_rows, wall, sum(cpu),
                      sum(totals), trials)
        print((top / "sweep.md").read_text())
    else:
        print((top / "table.md").read_text())
    print(f"montecarlo: {sum(totals)} runs in {wall:.0f} s on {args.engine}; wrote "
          f"{', '.join(str(f) for f in folders)} (runs.csv, table.md, table.csv, metrics.png, summary.json)"
          f"{' and ' + str(top / 'sweep.md') if len(grid) > 1 else ''}")
    return 0


def write_summary(path: Path, labels, grid, args, engine: dict, runs: int, settings_rows, wall: float, cpu: float,
                  new_runs: int, trials=()) -> None:
    """``summary.json``: what was run (settings, seeds, engine), how long it took, and which runs failed."""
    import json

    failed = [{"setting": label, "rho": r["rho"], "index": r["index"], "method": r["method"], "outcome": r["outcome"],
               "reason": r.get("reason", "")}
              for label, rows in zip(labels, settings_rows) for r in rows if not r["success"]]
    summary = {
        "settings": [{"label": label, "parameters": {f"{n}.{p}": v for (n, p), v in s.items()}}
                     for label, s in zip(labels, grid)],
        "trials": {"seed": args.seed, "runs_per_density": runs, "densities": args.densities, "methods": args.methods,
                   "max_time_s": args.max_time},
        "engine": engine,
        "runs": sum(len(rows) for rows in settings_rows), "new_runs": new_runs,
        "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
        "runs_per_minute": round(60.0 * new_runs / wall, 2) if wall > 0 and new_runs else None,
        "failures": {"count": len(failed), "runs": failed},
        "redrawn": {"trials": sum(1 for t in trials if t.redraws), "worlds": sum(t.redraws for t in trials),
                    "unreachable_kept": sum(1 for t in trials if not t.goal_reachable)},
    }
    path.write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
