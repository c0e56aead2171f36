"""Protective stops counted as the study, the demo, the soak and the console count them."""

import math

from lrm_nav.core.safety import ProtectiveStops, SafetyState, SafetyVerdict


def verdict(state: SafetyState, v: float = 0.0, w: float = 0.0) -> SafetyVerdict:
    return SafetyVerdict(v=v, w=w, state=state, reason="", nearest_m=math.inf, scale=0.0)


def test_a_stop_is_counted_once_when_it_begins_and_kept_with_when_it_held():
    stops = ProtectiveStops()
    stream = [(0.0, verdict(SafetyState.CLEAR, 0.3)), (0.1, verdict(SafetyState.STOP)),
              (0.2, verdict(SafetyState.STOP)), (0.3, verdict(SafetyState.CLEAR, 0.1)),
              (0.4, verdict(SafetyState.DROP)), (0.5, verdict(SafetyState.ESTOP))]
    begun = [stops.update(t, v.protective) for t, v in stream]
    assert begun == [False, True, False, False, True, False]  # drop then estop: one stop, held on
    assert stops.count == 2 and stops.spans(0.9) == [(0.1, 0.3), (0.4, 0.9)]


def test_a_motion_away_let_through_and_a_slowdown_are_not_protective_stops():
    stops = ProtectiveStops()
    for t, v in enumerate([verdict(SafetyState.STOP, -0.05), verdict(SafetyState.STOP, 0.0, 0.2),
                           verdict(SafetyState.SLOWDOWN, 0.2), verdict(SafetyState.TILT, 0.0)]):
        stops.update(float(t), v.protective)
    assert stops.count == 0 and stops.spans(9.0) == []


def test_the_monitors_status_object_is_read_by_its_flag_and_by_its_state_where_it_has_none():
    stops = ProtectiveStops(keep_spans=False)
    assert stops.update_status(0.0, verdict(SafetyState.STOP, -0.05).as_status()) is False
    assert stops.update_status(0.1, verdict(SafetyState.STOP).as_status()) is True
    assert stops.update_status(0.2, {"state": "clear"}) is False
    assert stops.update_status(0.3, {"state": "lost"}) is True  # an older monitor's status: by its state
    assert stops.update_status(0.4, {"state": "clear"}) is False
    assert stops.count == 2 and stops.spans(1.0) == []  # only the count kept


def test_a_stop_begun_with_the_chair_at_rest_is_counted_but_not_as_braked():
    stops = ProtectiveStops()
    stops.update(0.0, True, (0.6, 0.0))  # braking from 0.6 m/s
    stops.update(0.5, False, (0.0, 0.0))
    stops.update(1.0, True, (0.01, 0.02))  # a person walks into the chair standing still
    stops.update(1.5, False)
    stops.update(2.0, True, (0.0, -0.4))  # turning on the spot
    assert (stops.count, stops.braked) == (3, 2)


def test_a_flag_that_is_not_a_bool_is_not_believed_and_an_unknown_speed_counts_as_moving():
    stops = ProtectiveStops()
    assert stops.update_status(0.0, {"state": "clear", "protective": "false"}) is False  # by the state
    assert stops.update_status(0.1, {"state": "stop", "protective": "false"}, (float("nan"), 0.0)) is True
    assert (stops.count, stops.braked) == (1, 1)
