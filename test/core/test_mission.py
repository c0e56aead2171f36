"""/lrm/mission/status as one typed message: written by the controller node, read by the mission runner."""

import json

import pytest

from lrm_nav.core.mission import MissionState, MissionStatus, RecoveryStep, stall_count


def test_a_status_goes_to_json_and_back_whole():
    status = MissionStatus("goal-3", [1.0, -2.5, 0.0], MissionState.STALLED, "stalled (x): recovery 2: backing up", 2)
    text = status.to_json()
    assert json.loads(text) == {"mission": "goal-3", "goal": [1.0, -2.5, 0.0], "state": "stalled",
                                "reason": "stalled (x): recovery 2: backing up", "recovery": 2}
    assert MissionStatus.from_json(text) == status
    # A status from before the recovery field (a recorded bag) reads as no recovery under way.
    old = MissionStatus.from_json('{"mission": "goal-1", "goal": null, "state": "active", "reason": "new goal"}')
    assert old.recovery == 0 and old.state is MissionState.ACTIVE


@pytest.mark.parametrize("text", ["not json", "[]", '{"mission": "g", "state": "flying", "reason": "r"}',
                                  '{"state": "active", "reason": "r"}', '{"mission": "g", "state": "active"}'])
def test_what_is_not_a_status_is_refused_with_a_reason(text):
    with pytest.raises(ValueError, match="not a mission status"):
        MissionStatus.from_json(text)


def test_stalls_are_counted_by_the_recovery_number_not_by_the_words():
    steps = [RecoveryStep(1, "stalled (a): recovery 1: waiting"), RecoveryStep(1, "stalled (a): recovery 1: backing up"),
             RecoveryStep(2, "stalled (b): recovery 2: waiting"), RecoveryStep(1, "stalled (a): recovery 1: waiting")]
    assert stall_count(steps) == 3  # 1, 2, then a new goal's first
    assert stall_count([]) == 0
