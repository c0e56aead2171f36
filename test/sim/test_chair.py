"""The pymunk Q500M: speed tracking, terrain, slopes, collisions counted once, determinism."""

import math

import pytest

from lrm_nav.sim.chair import Contact, SimulatedChair, ground_quaternion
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


def test_driving_into_a_standing_person_is_one_person_contact_the_chair_made():
    # People are sensors to the physics (the crowd moves them; the chair never bounces off or is shoved by
    # one): the touch is counted once, as the chair's doing.
    chair = SimulatedChair()
    for _ in range(int(round(6.0 / DT))):
        chair.set_people([[2.0, 0.0]], 0.25, DT)
        chair.step(0.5, 0.0, DT)
    assert chair.contacts_by == {"structure": 0, "person": 1}
    assert chair.person_contacts == {Contact.CHAIR_INTO_PERSON: 1, Contact.PERSON_INTO_CHAIR: 0}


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
