"""The demo over many seeds: its seeds, its totals and the targets it checks (the runs themselves are the
demo's, tested in test/integration/test_demo_mission.py)."""

import pytest

from lrm_nav.demo.seeds import aggregate, markdown, parse_seeds


def mission(name, reached=True, stops=0, jerk=1.8, away=1.5, **contacts):
    return {"mission": name, "reached": reached, "reason": "" if reached else "timed out after 150.0 s",
            "safety_stops": stops, "stops_braked": stops // 2, "jerk_p95": jerk, "jerk_p95_away": away,
            **{kind: contacts.get(kind, 0) for kind in ("structure", "chair_into_person", "person_into_chair",
                                                       "drop_off")}}


def run(seed, rho, missions, note=""):
    return {"seed": seed, "rho": rho, "missions": missions, "code": 0, "wall_s": 200.0, "note": note}


def test_seeds_are_read_as_ranges_and_lists():
    assert parse_seeds("1-10") == list(range(1, 11))
    assert parse_seeds("1-3,7") == [1, 2, 3, 7] and parse_seeds("4") == [4]
    with pytest.raises(ValueError):
        parse_seeds("one")


def test_runs_within_the_targets_meet_them_and_each_shortfall_is_named():
    good = [run(1, 1.0, [mission("intake", stops=1), mission("transfer", stops=2), mission("egress")]),
            run(1, 2.0, [mission("intake"), mission("transfer", stops=3), mission("egress", jerk=2.2)])]
    summary = aggregate(good, planned=2, wanted_missions=3)
    assert all(summary["checks"].values()), summary
    assert summary["totals"]["stops_per_run"] == 3.0 and summary["totals"]["jerk_p95_worst"] == 2.2

    bad = [run(2, 1.0, [mission("intake", stops=9, person_into_chair=2), mission("transfer", reached=False),
                        mission("egress", away=4.0, chair_into_person=1)]),
           run(2, 2.0, [mission("intake", drop_off=1)], note="not finished in 1200 s")]
    checks = aggregate(bad, planned=3, wanted_missions=3)["checks"]
    failed = {name for name, ok in checks.items() if not ok}
    assert failed == {"every run ran", "every mission reached", "protective stops per run <= 3",
                      "jerk p95 away from stops <= 2", "no contact caused by the chair", "no drop-off"}
    # A person walking into the chair is not the chair's doing.
    people_only = [run(3, 1.0, [mission(n, person_into_chair=3) for n in ("intake", "transfer", "egress")])]
    assert aggregate(people_only, 1, 3)["checks"]["no contact caused by the chair"]
    text = markdown(bad, aggregate(bad, 3, 3), "two seeds")
    assert "| 2 | 1 | 2 of 3 | 9 (4) |" in text and "transfer: timed out after 150.0 s" in text
    assert "not finished in 1200 s" in text and "| no drop-off | NO |" in text and "1 not run" not in text
    assert "2 not run" in text  # the unfinished run's two missions that never ran
