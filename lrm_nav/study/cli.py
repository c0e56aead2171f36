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
from multiprocessing import get_context
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lrm_nav.study.runner import METHODS, StudySettings, load_study, run_trial
from lrm_nav.study.trials import make_trials
from lrm_nav.world_files import load_layout

FIELDS = ["index", "rho", "world_seed", "profile", "method", "outcome", "success", "path_m", "shortest_m", "spl",
          "clearance_m", "collisions", "collided", "high_risk_entry", "peak_risk", "time_s", "structure_contacts",
          "person_contacts"]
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


def _job(args):
    trial, method, study, max_time, path_file = args
    record = run_trial(trial, method, study, keep_path=path_file is not None, max_time=max_time)
    if path_file is not None:  # saved beside runs.csv, so a resumed study can still draw it
        np.save(path_file, record.pop("path"))
    return record


def read_runs(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for row in rows:
        for key in ("index", "world_seed", "success", "collisions", "collided", "high_risk_entry",
                    "structure_contacts", "person_contacts"):
            row[key] = int(row.get(key) or 0)
        for key in ("rho", "path_m", "shortest_m", "spl", "clearance_m", "peak_risk", "time_s"):
            row[key] = float(row[key])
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
    lines += ["", "## Beyond the paper: contact events per run by what was hit (mean over all runs)", "",
              "| rho | " + " | ".join(f"{LABELS[m]} structures | {LABELS[m]} people" for m in order) + " |",
              "| --- |" + " --- | --- |" * len(order)]
    for rho in densities:
        cells = []
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            for key in ("structure_contacts", "person_contacts"):
                cells.append(f"{np.mean([r[key] for r in runs]):.2f}" if runs else "—")
        lines.append(f"| {rho:g} | " + " | ".join(cells) + " |")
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", help="the study's settings (default: the package's config/montecarlo.yaml)")
    parser.add_argument("--runs", type=int, help="runs per density (default: the config's, 50)")
    parser.add_argument("--densities", type=float, nargs="+", help="default: the config's, 1.0 1.5 2.0")
    parser.add_argument("--methods", nargs="+", choices=list(METHODS), help="default: the config's, all four")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, help="seed of the trials (default: the config's, 0)")
    parser.add_argument("--out", default="out/montecarlo")
    parser.add_argument("--resume", action="store_true", help="keep runs.csv and skip the runs it has")
    parser.add_argument("--quick", action="store_true", help="5 runs per density")
    parser.add_argument("--max-time", type=float, default=0.0, help="cap each run's simulated time (s)")
    args = parser.parse_args(argv)
    study = load_study(args.config)
    runs = 5 if args.quick else (args.runs or study.runs)
    args.densities = args.densities or list(study.densities)
    args.methods = args.methods or list(study.methods)
    args.seed = study.seed if args.seed is None else args.seed
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "runs.csv"
    if not args.resume:
        csv_path.unlink(missing_ok=True)
        for old in (out / "paths").glob("*.npy"):
            old.unlink()
    done = {(r["method"], r["rho"], r["index"]) for r in read_runs(csv_path)}
    trials = make_trials(runs, args.densities, args.seed, load_layout())
    drawn = {(t.rho, t.index) for t in drawn_trials(trials)}
    (out / "paths").mkdir(exist_ok=True)
    jobs = [(t, m, study, args.max_time, _path_file(out, t.rho, t.index, m) if (t.rho, t.index) in drawn else None)
            for t in trials for m in args.methods if (m, t.rho, t.index) not in done]
    new_file = not csv_path.exists()
    # Each worker is one process on one core: library threads beside it would only contend for the cores.
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
    start = time.monotonic()
    with csv_path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        if new_file:
            writer.writeheader()
        bar = tqdm(total=len(jobs), unit="run", desc="study", dynamic_ncols=True, file=sys.stderr)
        failures = 0
        with get_context("spawn").Pool(max(1, args.workers)) as pool:
            # A worker takes all methods of a trial at once, and builds the trial's world only once.
            chunk = max(1, len(args.methods))
            for record in pool.imap_unordered(_job, jobs, chunksize=chunk):
                writer.writerow(record)
                f.flush()  # an interrupted study loses nothing
                failures += not record["success"]
                bar.set_postfix(failed=failures)
                bar.update()
        bar.close()
    rows = [r for r in read_runs(csv_path) if r["method"] in args.methods and r["rho"] in args.densities]
    write_tables(out, rows, args.densities, args.methods)
    write_plots(out, rows, args.densities, args.methods)
    paths = write_path_plots(out, trials, args.methods, study)
    print((out / "table.md").read_text())
    print(f"montecarlo: {len(jobs)} runs in {time.monotonic() - start:.0f} s; wrote {out}/runs.csv, table.md, "
          f"table.csv, metrics.png{', paths.png' if paths else ''}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
