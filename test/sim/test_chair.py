"""The pymunk Q500M: speed tracking, terrain, slopes, collisions counted once, determinism."""

import math

import pytest

from lrm_nav.sim.chair import SimulatedChair, ground_quaternion
from lrm_nav.sim.scenario import ScenarioError, parse_scenario

DT = 0.02


def drive(chair, v, w, seconds):
    for _ in range(int(round(seconds / DT))):
        chair.step(v, w, DT)
    return chair


def test_tracks_speed_on_hard_flat_ground():
    chair = drive(SimulatedChair(), 0.5, 0.0, 3.0)
    x, y, yaw = chair.pose
    assert chair.velocity[0] == pytest.approx(0.5, abs=0.01)
    assert x == pytest.approx(1.5, abs=0.1) and abs(y) < 1e-6
    drive(chair, 0.0, 0.4, 1.0)
    assert chair.pose[2] == pytest.approx(0.4, abs=0.02)


def test_mud_slips_and_a_hill_pulls():
    mud = parse_scenario({"terrain": [{"type": "mud", "circle": [0, 0, 50]}]})
    assert drive(SimulatedChair(mud), 0.5, 0.0, 3.0).velocity[0] == pytest.approx(0.375, abs=0.01)
    # A 1.5 m high hill of radius 6 m: steepest grade pi * 1.5 / 12 = 0.39 (21 degrees), beyond what the
    # motors hold (600 N vs 250 kg * g * 0.37): driving up it the chair slows and rolls back.
    hill = parse_scenario({"hills": [{"center": [3.0, 0.0], "radius": 6.0, "height": 1.5}]})
    chair = drive(SimulatedChair(hill, initial_pose=(0.0, 0.0, 0.0)), 0.5, 0.0, 6.0)
    assert chair.pose[0] < 1.5
    gentle = parse_scenario({"hills": [{"center": [3.0, 0.0], "radius": 6.0, "height": 0.3}]})
    assert drive(SimulatedChair(gentle), 0.5, 0.0, 3.0).pose[0] > 1.2  # 4.5 degrees: no trouble


def test_collision_with_an_obstacle_is_one_contact_event_and_stops_the_chair():
    wall = parse_scenario({"obstacles": [{"polygon": [[2.0, -2.0], [2.5, -2.0], [2.5, 2.0], [2.0, 2.0]]}]})
    chair = drive(SimulatedChair(wall), 0.5, 0.0, 8.0)
    assert chair.contacts == 1
    assert chair.pose[0] < 2.0 - 0.55 + 0.05  # its front (0.55 m ahead) is at the wall
    assert abs(chair.velocity[0]) < 0.1
    drive(chair, -0.3, 0.0, 1.0)
    drive(chair, 0.5, 0.0, 3.0)
    assert chair.contacts == 2
    assert chair.contacts_by == {"structure": 2, "person": 0}


def test_driving_into_a_standing_person_is_a_person_contact():
    chair = SimulatedChair()
    for _ in range(int(round(6.0 / DT))):
        chair.set_people([[2.0, 0.0]], 0.25, DT)
        chair.step(0.5, 0.0, DT)
    assert chair.contacts_by == {"structure": 0, "person": 1}
    assert chair.pose[0] < 2.0 - 0.25 - 0.55 + 0.05


def test_people_give_way_to_the_chair_then_step_round_it_and_walk_on_when_it_is_behind_them():
    import numpy as np

    from lrm_nav.sim.crowd import Crowd, Person

    towards = Person(np.array([[5.0, 0.0], [-15.0, 0.0]]), 1.0, 0.0)  # walks -x from x = 5
    away = Person(np.array([[-0.5, 0.5], [-20.5, 0.5]]), 1.0, 0.0)  # walks -x, the chair just behind it
    crowd = Crowd([towards, away], yield_distance=1.5, max_wait=4.0, sidestep=1.2)
    chair = (0.0, 0.0)
    for _ in range(60):  # 6 s
        crowd.advance(0.1, chair)
    first, second = crowd.positions()
    assert 1.4 <= first[0] <= 1.6 and first[1] == pytest.approx(0.0)  # waits just short of the chair
    assert second[0] == pytest.approx(-6.5)  # the chair behind it is not in its way: 6 m walked
    closest = np.inf
    for _ in range(100):  # 10 s more: after 4 s of waiting it steps aside and walks round
        closest = min(closest, float(np.hypot(*crowd.advance(0.1, chair)[0])))
    first = crowd.positions()[0]
    assert first[0] < -3.0  # walked on past the chair
    assert closest >= 1.05  # it stepped round the chair, never into it


def test_same_commands_same_path():
    scenario = parse_scenario({"terrain": [{"type": "grass", "polygon": [[1, -1], [3, -1], [3, 1], [1, 1]]}],
                               "hills": [{"center": [2, 1], "radius": 2, "height": 0.2}]})
    a = drive(SimulatedChair(scenario), 0.6, 0.2, 5.0).pose
    b = drive(SimulatedChair(scenario), 0.6, 0.2, 5.0).pose
    assert a == b


def test_ground_quaternion_pitches_up_a_slope():
    q = ground_quaternion(0.0, 0.1, 0.0)  # rising 10% along +x, heading +x: nose up
    pitch = math.asin(2 * (q[3] * q[1] - q[2] * q[0]))
    assert pitch == pytest.approx(-math.atan(0.1), abs=1e-9)  # REP 103: nose up is negative pitch
    q = ground_quaternion(math.pi, 0.0, 0.0)
    assert abs(q[2]) == pytest.approx(1.0) and abs(q[3]) < 1e-9


def test_bad_scenarios():
    with pytest.raises(ScenarioError, match="unknown type 'lava'"):
        parse_scenario({"terrain": [{"type": "lava", "circle": [0, 0, 1]}]})
    with pytest.raises(ScenarioError, match="polygon or a circle"):
        parse_scenario({"obstacles": [{"box": [0, 0]}]})
