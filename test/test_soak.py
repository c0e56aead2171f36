"""The soak run's parts that need no graph: the mission plan, the bounds, the verdicts on a report."""

import time

from lrm_nav.core.mission import MissionOutcome, RecoveryStep
from lrm_nav.orchestration.missions import MissionResult
from lrm_nav.sim.world import generate_world
from lrm_nav.demo.soak import MAX_SAMPLES, SoakPlan, bounded_append, soak_markdown, verdicts
from lrm_nav.sim.world_files import load_layout


def Result(reached, reason="all goals reached", outcome=None):
    outcome = outcome or (MissionOutcome.REACHED if reached else MissionOutcome.ABORTED)
    return MissionResult("soak", outcome, reason, 0.0, 12.5, recoveries=[RecoveryStep(1, "stalled (x): recovery 1: waiting")])


def test_missions_go_between_named_places_through_the_module_doors():
    world = generate_world(1, 1.0, load_layout())
    plan = SoakPlan(world, minutes=10.0, seed=3, start_place="triage")
    seen = set()
    for _ in range(40):
        name, mission = plan.next(None)
        here, to = plan._current[:2]
        assert here != to and name.endswith(f"{here} -> {to}")
        goals = mission["goals"]
        if here in plan.modules:
            assert goals[0] == f"{here}_door"  # out of a module through its door
        if to in plan.modules:
            assert goals[-2:] == [f"{to}_door", to]
        else:
            assert goals[-1] == to
        assert mission["timeout"] > 60.0  # room for the way, not a blanket minute
        plan.done(Result(True))
        assert plan.here == to
        seen.add(to)
    assert seen == set(plan.places)  # every place is drawn in time


def test_a_failed_mission_starts_the_next_from_where_the_chair_stopped():
    world = generate_world(1, 1.0, load_layout())
    plan = SoakPlan(world, minutes=10.0, seed=0, start_place="staging")
    plan.next(None)
    plan.done(Result(False, "aborted: stalled (no route past lethal cells)"))
    assert plan.missions[-1]["outcome"] == "aborted" and plan.missions[-1]["reason"].startswith("aborted")
    module = world.tents[0]
    name, mission = plan.next((0.0, module.inside[0], module.inside[1], 0.0))  # stopped inside a module
    assert plan._current[0] == module.name and mission["goals"][0] == f"{module.name}_door"
    plan.done(Result(False, "timed out after 90 s (last status: tracking the route)", MissionOutcome.TIMEOUT))
    assert plan.missions[-1]["outcome"] == "timeout"
    name, _ = plan.next((0.0, 1.0, 2.0, 0.0))  # on open ground: named by where it is
    assert "(1.0, 2.0) ->" in name


def test_no_mission_is_drawn_once_the_time_is_up():
    world = generate_world(1, 1.0, load_layout())
    plan = SoakPlan(world, minutes=0.001, seed=0, start_place="triage")
    assert plan.next(None) is not None
    time.sleep(0.1)
    assert plan.next(None) is None


def test_a_series_keeps_its_bound_by_halving_its_resolution():
    series = []
    for i in range(3 * MAX_SAMPLES):
        bounded_append(series, [i, 1.0])
    assert len(series) <= MAX_SAMPLES and series[0][0] == 0 and series[-1][0] == 3 * MAX_SAMPLES - 1


def report(rss_end, fused_end):
    t = list(range(0, 3601, 10))
    rss = [[s, 200.0 if s < 3000 else rss_end] for s in t]
    fused = [[s, 10.0 if s < 3000 else fused_end] for s in t]
    return {"ran_s": 3600.0, "minutes": 60, "nodes": {"risk_fusion": {"rss_mb": rss, "cpu": [[s, 0.1] for s in t]}},
            "rates_hz": {"/lrm/risk/fused": fused, "/lrm/risk/slope": [[s, 0.0] for s in t]},
            "missions": [{"from": "triage", "to": "staging", "outcome": "aborted", "reason": "", "time_s": 3.0,
                          "stalls": 0},
                         {"from": "staging", "to": "module_a", "outcome": "reached", "reason": "", "time_s": 50.0,
                          "stalls": 1, "safety_stops": 3, "jerk_p95": 1.874, "jerk_p95_away": 1.25}],
            "contacts": {"structure": 0, "chair_into_person": 0, "person_into_chair": 0, "drop_off": 0},
            "disk_mb": {"logs": 1.0, "recording": 2.0}, "log_mb": {}, "restarts": {}, "outages": []}


def test_verdicts_catch_growing_memory_and_a_falling_rate():
    flat = verdicts(report(205.0, 9.8))
    assert flat["memory"]["risk_fusion"]["ok"] and flat["rates"]["/lrm/risk/fused"]["ok"]
    assert flat["rates"]["/lrm/risk/slope"]["ok"]  # latched: no rate to hold
    assert flat["unexplained_failures"] == 1  # an abort with no reason is counted
    grown = verdicts(report(260.0, 7.0))
    assert not grown["memory"]["risk_fusion"]["ok"] and abs(grown["memory"]["risk_fusion"]["growth"] - 0.3) < 1e-9
    assert not grown["rates"]["/lrm/risk/fused"]["ok"]
    text = soak_markdown(report(260.0, 7.0), grown, chaos=True)
    assert "| risk_fusion | 10.0 | 200.0 | 260.0 | +30.0% | 0 |" in text and "NO" in text
    # Protective stops, jerk p95 overall and away from them.
    assert "| 2 | staging | module_a | reached | 50.0 | 1 | 3 | 1.87, 1.25 |" in text
    assert "| 1 | triage | staging | aborted | 3.0 | 0 | - | -, - |" in text  # not measured: said so, not 0
    assert "Protective stops (the monitor zeroing the command by a stopping rule, braked at emergency_decel): " \
           "3 in 1 missions" in text


def test_a_node_restarted_after_the_mark_is_judged_in_its_latest_life():
    r = report(205.0, 10.0)
    # Killed at 2000 s (chaos): its old process grew to 300 MB, the new one starts at 150 and stays there.
    r["nodes"]["risk_fusion"]["rss_mb"] = [[t, 200.0 + t / 20.0 if t < 2000 else 150.0] for t in range(0, 3601, 10)]
    r["nodes"]["risk_fusion"]["lives"] = [0.0, 2000.0]
    checked = verdicts(r)["memory"]["risk_fusion"]
    assert checked["from_s"] == 2060.0 and checked["at_mark_mb"] == 150.0 and checked["growth"] == 0.0
    assert checked["ok"]
    r["nodes"]["risk_fusion"]["lives"] = [0.0]  # the same numbers in one life: a drop, not growth
    assert verdicts(r)["memory"]["risk_fusion"]["from_s"] == 600.0
