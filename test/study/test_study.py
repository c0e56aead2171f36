"""The Monte-Carlo study: paired trials, a real run's record, and the tables built from runs.csv."""

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from lrm_nav.study.cli import main
from lrm_nav.study.report import FIELDS, paired, read_runs, summarise
from lrm_nav.study.runner import METHODS, run_trial
from lrm_nav.study.trials import PROFILES, Trial, make_trials
from lrm_nav.sim.world_files import load_layout

LAYOUT = load_layout()


ROOT = Path(__file__).resolve().parents[2]


def test_trials_are_paired_and_reproducible():
    a, b = make_trials(4, [1.0, 2.0], 3, LAYOUT), make_trials(4, [1.0, 2.0], 3, LAYOUT)
    assert a == b and len(a) == 8
    assert [t.profile for t in a[:3]] == list(PROFILES)
    assert len({t.world_seed for t in a}) == 8  # every trial its own world
    assert make_trials(4, [1.0], 4, LAYOUT)[0].world_seed != a[0].world_seed


def test_a_short_run_gives_a_complete_record():
    # Triage to 3 m south (seed 1 has clear ground there): a quick success.
    trial = Trial(0, 1.0, 1, "intake", (-24.0, 0.0, -1.5708), (-24.0, -3.0))
    r = run_trial(trial, "noisy_or", max_time=30.0)
    assert r["outcome"] == "success" and r["success"] == 1
    assert 2.5 < r["path_m"] < 5.0 and 0.5 <= r["spl"] <= 1.0
    assert r["collisions"] == 0 and r["clearance_m"] > 0.3
    assert 0.0 <= r["peak_risk"] <= 1.0 and r["high_risk_entry"] in (0, 1)


def fake_rows():
    rng = np.random.default_rng(0)
    rows = []
    for rho in (1.0, 2.0):
        for i in range(6):
            for method in ("noisy_or", "none"):
                collisions = int(rng.integers(0, 3))
                rows.append({"index": i, "rho": rho, "world_seed": i, "profile": "intake", "method": method,
                             "outcome": "success", "success": 1, "path_m": 10.0, "shortest_m": 9.0,
                             "spl": float(rng.uniform(0.5, 1.0)), "clearance_m": float(rng.uniform(0, 1)),
                             "collisions": collisions, "collided": int(collisions > 0),
                             "high_risk_entry": int(rng.integers(0, 2)), "peak_risk": float(rng.uniform(0.3, 1)),
                             "time_s": 30.0})
    return rows


def test_table_has_the_papers_layout_and_sane_values():
    rows = fake_rows()
    table, numbers = summarise(rows, [1.0, 2.0], ["noisy_or", "none"])
    assert len(table) == 6 * 2 and all(len(line) == 4 for line in table)
    assert [line[0] for line in table[::2]] == ["SPL", "Obstacle clearance (m)", "Collision Rate (%)", "Collisions",
                                               "High-Risk Zone Entry Rate (%)", "Conditional Peak Risk"]
    for (name, rho, method), v in numbers.items():
        assert math.isfinite(v)
        if "%" in name:
            assert 0.0 <= v <= 100.0
    comparisons = paired(rows, [1.0, 2.0], ["noisy_or", "none"])
    assert len(comparisons) == 2 and all(len(c) == 6 for c in comparisons)


def test_resume_skips_what_is_done(tmp_path):
    out = tmp_path / "study"
    out.mkdir()
    from lrm_nav.study.runner import trial_answer

    # The runs of the trials make_trials(6, [1.0, 2.0], 0, ...) gives (indices 0..5 per density, each with
    # its world, as the study draws it), all done already.
    worlds = {(t.rho, t.index): t.world_seed for t in make_trials(6, [1.0, 2.0], 0, LAYOUT, answer=trial_answer)}
    rows = [{**r, "world_seed": worlds[(r["rho"], r["index"])]} for r in fake_rows()]
    with (out / "runs.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    assert main(["--runs", "6", "--densities", "1.0", "2.0", "--methods", "noisy_or", "none", "--resume",
                 "--out", str(out), "--workers", "1"]) == 0
    assert len(read_runs(out / "runs.csv")) == len(rows)  # nothing was run again
    # A row of another world for the same index (a trial since redrawn) is not taken as done.
    stale = [{**r, "world_seed": r["world_seed"] + 1} if r["index"] == 0 and r["rho"] == 1.0 else r for r in rows]
    with (out / "runs.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(stale)
    assert main(["--runs", "6", "--densities", "1.0", "2.0", "--methods", "noisy_or", "none", "--resume",
                 "--out", str(out), "--workers", "1", "--max-time", "5"]) == 0
    assert len(read_runs(out / "runs.csv")) == len(rows) + 2  # that trial's two methods, run again
    assert (out / "table.md").read_text().count("|") > 50 and (out / "metrics.png").exists()


def test_resume_refuses_a_runs_csv_of_other_columns(tmp_path):
    # Rows appended under an older header would be read back shifted (counts taken for accelerations).
    out = tmp_path / "study"
    out.mkdir()
    older = [f for f in FIELDS if f not in ("stops_braked", "jerk_p95_away")]
    with (out / "runs.csv").open("w", newline="") as f:
        csv.DictWriter(f, fieldnames=older).writeheader()
    with pytest.raises(SystemExit, match="columns of another version"):
        main(["--runs", "1", "--densities", "1.0", "--methods", "none", "--resume", "--out", str(out),
              "--workers", "1", "--max-time", "1"])
    assert (out / "runs.csv").read_text().count("\n") == 1  # nothing appended


RANGES = {"SPL": (0.0, 1.0), "Obstacle clearance (m)": (0.0, 5.0), "Collision Rate (%)": (0.0, 100.0),
          "Collisions": (1.0, 1000.0), "High-Risk Zone Entry Rate (%)": (0.0, 100.0),
          "Conditional Peak Risk": (0.3, 1.0)}


def test_quick_study_end_to_end(tmp_path):
    """scripts/montecarlo --quick as README gives it: 5 worlds per density, 4 methods, 60 real runs."""
    out = tmp_path / "quick"
    done = subprocess.run([str(ROOT / "scripts" / "montecarlo"), "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    runs = read_runs(out / "runs.csv")
    assert len(runs) == 60 and {r["method"] for r in runs} == set(METHODS)
    assert all(0.0 <= r["spl"] <= 1.0 and r["clearance_m"] >= 0.0 and r["time_s"] > 0.0 for r in runs)
    assert sum(r["success"] for r in runs) >= 30  # most missions are reached
    with (out / "table.csv").open() as f:
        table = list(csv.reader(f))
    assert table[0] == ["Metric", "rho", "No risk", "Noisy-OR", "Max", "Log-odds"]
    assert len(table) == 1 + 6 * 3 and all(len(line) == 6 for line in table)
    for name, rho, *cells in table[1:]:
        low, high = RANGES[name]
        for cell in cells:
            if cell == "—":  # no run had a contact / an entry: the conditional mean is undefined
                assert name in ("Collisions", "Conditional Peak Risk")
                continue
            value = float(cell.split(" ± ")[0])
            assert math.isfinite(value) and low <= value <= high, (name, rho, cell)
    assert (out / "metrics.png").stat().st_size > 10_000 and (out / "table.md").exists()
    # One world per density drawn with all four paths, each path from the run's start.
    saved = sorted(p.name for p in (out / "paths").glob("*.npy"))
    assert saved == sorted(f"rho{rho}_run{i}_{m}.npy" for rho, i in (("1", 0), ("1.5", 1), ("2", 2)) for m in METHODS)
    trials = {(t.rho, t.index): t for t in make_trials(5, [1.0, 1.5, 2.0], 0, LAYOUT)}
    for name in saved:
        rho, run = name.split("_")[:2]
        path = np.load(out / "paths" / name)
        assert path.shape[1] == 2 and len(path) > 10
        np.testing.assert_allclose(path[0], trials[(float(rho[3:]), int(run[3:]))].start[:2])
    assert (out / "paths.png").stat().st_size > 20_000


def test_a_trial_whose_goal_cannot_be_reached_is_drawn_again_and_its_answer_kept():
    from lrm_nav.sim.truth import RouteAnswer

    asked = []

    def answer(world, start, goal):
        asked.append(world.seed)
        # The first world of trial 0 has no way to its goal; every later one does, with peak risk 0.4.
        return RouteAnswer(False, float("nan")) if len(asked) == 1 else RouteAnswer(True, 0.4)

    plain = make_trials(2, [1.0], 7, LAYOUT)
    trials = make_trials(2, [1.0], 7, LAYOUT, answer=answer)
    assert trials[0].redraws == 1 and trials[0].world_seed != plain[0].world_seed
    assert trials[1].redraws == 0 and trials[1].world_seed == plain[1].world_seed  # the rest as before
    assert all(t.goal_reachable and t.route_peak_risk == 0.4 for t in trials)
    assert all(t.goal_reachable and t.route_peak_risk == -1.0 for t in plain)  # not asked: unknown


def test_the_ground_truth_answer_of_a_real_trial():
    from lrm_nav.study.runner import trial_answer
    from lrm_nav.sim.world import generate_world

    trial = make_trials(1, [1.0], 0, LAYOUT)[0]
    found = trial_answer(generate_world(trial.world_seed, trial.rho, LAYOUT), trial.start, trial.goal)
    assert found.reachable and 0.0 <= found.peak_risk < 1.0
    # A goal inside a tent wall cannot be reached.
    world = generate_world(trial.world_seed, trial.rho, LAYOUT)
    box = world.wall_boxes()[0]
    wall = ((box[0] + box[1]) / 2.0, (box[2] + box[3]) / 2.0)
    assert not trial_answer(world, trial.start, wall).reachable


def test_a_swept_resolution_moves_the_sites_lattice_and_the_study_drives_field_sims_gate(tmp_path):
    import dataclasses

    from lrm_nav.sim.world import generate_world
    from lrm_nav.sim.world_files import write_world
    from lrm_nav.study.runner import freeze_overrides, load_study, run_stack, trial_overrides, trial_setting

    world = generate_world(3, 1.0, LAYOUT)
    files = write_world(world, tmp_path)
    for resolution in (0.3, 0.25, 0.2):
        study = dataclasses.replace(load_study(), overrides=freeze_overrides({"risk_fusion": {"resolution": resolution}}))
        xmin, ymin = trial_overrides(study, world, files)["slope_layer"]["extent"][:2]
        for corner in (xmin, ymin):  # on the fused map's lattice, whatever the resolution
            assert abs(corner / resolution - round(corner / resolution)) < 1e-9, (resolution, corner)
    trial = make_trials(1, [1.0], 0, LAYOUT)[0]
    setting = trial_setting(trial, load_study())
    assert run_stack(setting, "noisy_or").drive == setting.field.driver.drive


def test_table_cells_are_the_hand_computed_figures():
    # Three runs of one method at one density, their Table I cells worked out by hand.
    base = {"method": "noisy_or", "rho": 1.0, "outcome": "success", "success": 1}
    rows = [{**base, "index": 0, "spl": 1.0, "clearance_m": 0.5, "collided": 0, "collisions": 0,
             "high_risk_entry": 0, "peak_risk": 0.1},
            {**base, "index": 1, "spl": 0.8, "clearance_m": 0.3, "collided": 1, "collisions": 2,
             "high_risk_entry": 1, "peak_risk": 0.6},
            {**base, "index": 2, "spl": 0.6, "clearance_m": 0.1, "collided": 1, "collisions": 4,
             "high_risk_entry": 1, "peak_risk": 0.8}]
    table, numbers = summarise(rows, [1.0], ["noisy_or"])
    cells = {line[0]: line[2] for line in table}
    # SPL mean 0.8, population std sqrt(((0.2)^2 + 0 + (0.2)^2) / 3) = 0.163; clearance 0.3 +- 0.163.
    assert cells["SPL"] == "0.80 ± 0.16" and cells["Obstacle clearance (m)"] == "0.30 ± 0.16"
    assert cells["Collision Rate (%)"] == "66.7"  # 2 of 3 runs collided
    assert cells["Collisions"] == "3.00 ± 1.00"  # over the runs that collided: 2 and 4
    assert cells["High-Risk Zone Entry Rate (%)"] == "66.7"
    assert cells["Conditional Peak Risk"] == "0.70 ± 0.10"  # over the runs that entered: 0.6 and 0.8
    assert numbers[("SPL", 1.0, "noisy_or")] == pytest.approx(0.8)
