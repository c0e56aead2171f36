"""What a study writes: ``runs.csv`` (its columns and reader), ``table.md`` / ``table.csv`` in the layout
of the paper's Table I with the paired comparisons (bootstrap confidence intervals), the plots, the sweep's
differences and ``summary.json``."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from lrm_nav.core.q500m import STOP_MARGIN_S
from lrm_nav.study.runner import StudySettings
from lrm_nav.study.sweep import POSE
from lrm_nav.study.trials import RunOutcome


FIELDS = ["index", "rho", "world_seed", "profile", "method", "outcome", "success", "path_m", "shortest_m", "spl",
          "clearance_m", "collisions", "collided", "high_risk_entry", "peak_risk", "time_s", "structure_contacts",
          "person_contacts", "contacts_chair_into_person", "contacts_person_into_chair", "drop_offs", "recoveries",
          "safety_interventions", "protective_stops", "stops_braked", "accel_peak", "accel_p95", "jerk_peak",
          "jerk_p95", "jerk_p95_away", "goal_reachable", "route_peak_risk", "redraws", "pose_ate_m", "pose_max_m",
          "pose_rpe_m", "odometry_jumps", "registrations", "reason"]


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
                    "contacts_person_into_chair", "drop_offs", "recoveries", "safety_interventions",
                    "protective_stops", "stops_braked", "odometry_jumps", "registrations"):
            row[key] = int(row.get(key) or 0)
        for key in ("rho", "path_m", "shortest_m", "spl", "clearance_m", "peak_risk", "time_s"):
            row[key] = float(row[key])
        for key in ("pose_ate_m", "pose_max_m", "pose_rpe_m"):  # 0 in a runs.csv from before the localiser
            row[key] = float(row.get(key) or 0.0)
        for key in ("accel_peak", "accel_p95", "jerk_peak", "jerk_p95"):
            row[key] = float(row.get(key) or 0.0)
        # None in a runs.csv from before it, or for a run that was all protective stop.
        row["jerk_p95_away"] = float(row["jerk_p95_away"]) if row.get("jerk_p95_away") not in (None, "") else None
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
              "recoveries begun (each a wait, back-up, turn and replan) summed; drop-offs (a wheel over an edge,",
              "which ends the run); runs by outcome.", "",
              "| rho | method | runs | structure contacts | chair into person | person into chair | drop-offs | "
              "recoveries | " + " | ".join("reached" if o is RunOutcome.SUCCESS else o.value for o in RunOutcome) + " |",
              "|" + " --- |" * (8 + len(RunOutcome))]
    for rho in densities:
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            if not runs:
                continue
            sums = [sum(int(r.get(key, 0)) for r in runs) for key in
                    ("structure_contacts", "contacts_chair_into_person", "contacts_person_into_chair", "drop_offs",
                     "recoveries")]
            outcomes = [sum(1 for r in runs if r["outcome"] == o.value) for o in RunOutcome]
            lines.append(f"| {rho:g} | {LABELS.get(method, method)} | {len(runs)} | "
                         + " | ".join(str(v) for v in sums + outcomes) + " |")
    lines += ["", "## Ride comfort and the safety monitor", "",
              "Forward acceleration and jerk of the chair at the control rate, each run's peak and 95th "
              "percentile, averaged over the runs, and the jerk p95 away from the protective stops (no sample "
              f"within {STOP_MARGIN_S:g} s of one; averaged over the runs that have it); cycles whose command the "
              "safety monitor changed, and its protective stops begun, summed.", "",
              "| rho | method | peak accel (m/s^2) | p95 accel | peak jerk (m/s^3) | p95 jerk "
              "| p95 jerk away from stops | safety interventions | protective stops (braked from motion) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for rho in densities:
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            if runs:
                means = [np.mean([float(r.get(k) or 0.0) for r in runs]) for k in
                         ("accel_peak", "accel_p95", "jerk_peak", "jerk_p95")]
                away = [r["jerk_p95_away"] for r in runs if r.get("jerk_p95_away") is not None]
                lines.append(f"| {rho:g} | {LABELS.get(method, method)} | "
                             + " | ".join(f"{m:.2f}" for m in means)
                             + (f" | {np.mean(away):.2f}" if away else " | -")
                             + f" | {sum(int(r.get('safety_interventions') or 0) for r in runs)}"
                             + f" | {sum(int(r.get('protective_stops') or 0) for r in runs)}"
                             + f" ({sum(int(r.get('stops_braked') or 0) for r in runs)}) |")
    lines += ["", "## The pose the stack had, against the truth (evo)", "",
              "ATE: the position error in map at every control cycle (RMSE per run, then averaged; the worst "
              "single error over all runs); RPE: the error added per metre driven; odometry jumps (visual "
              "odometry losing track) and registrations applied, summed.", "",
              "| rho | method | mean ATE RMSE (m) | worst error (m) | mean RPE (m/m) | odometry jumps | registrations |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for rho in densities:
        for method in order:
            runs = [r for r in rows if r["method"] == method and abs(r["rho"] - rho) < 1e-9]
            if runs:
                lines.append(f"| {rho:g} | {LABELS.get(method, method)} | "
                             f"{np.mean([r['pose_ate_m'] for r in runs]):.3f} | "
                             f"{max(r['pose_max_m'] for r in runs):.3f} | "
                             f"{np.mean([r['pose_rpe_m'] for r in runs]):.3f} | "
                             f"{sum(r['odometry_jumps'] for r in runs)} | {sum(r['registrations'] for r in runs)} |")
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


def write_summary(path: Path, labels, grid, args, engine: dict, runs: int, settings_rows, wall: float, cpu: float,
                  new_runs: int, trials=()) -> None:
    """``summary.json``: what was run (settings, seeds, engine), how long it took, and which runs failed."""
    import json

    failed = [{"setting": label, "rho": r["rho"], "index": r["index"], "method": r["method"], "outcome": r["outcome"],
               "reason": r.get("reason", "")}
              for label, rows in zip(labels, settings_rows) for r in rows if not r["success"]]
    summary = {
        "settings": [{"label": label, "pose": s.get(POSE),
                      "parameters": {f"{n}.{p}": v for (n, p), v in s.items() if (n, p) != POSE}}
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
