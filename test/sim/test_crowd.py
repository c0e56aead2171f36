"""The social force crowd: people walk their routes, keep off each other and the walls, and treat the chair
as who they are (attentive: wait, then give way; late: round it at arm's length; never: into it)."""

import numpy as np
import pytest

from lrm_nav.sim.chair import Contact, SimulatedChair
from lrm_nav.sim.crowd import PERSON_RADIUS, Crowd, CrowdSettings, Person, kinds


def walker(x0, x1, y=0.0, speed=1.2):
    """Walks from (x0, y) to (x1, y) (and back: routes are closed)."""
    return Person(np.array([[x0, y], [x1, y]]), speed, 0.0)


def run(crowd, seconds, chair=(0.0, 0.0, 0.0), sim=None, dt=0.1):
    track = []
    for _ in range(int(seconds / dt)):
        track.append(crowd.advance(dt, chair if sim is None else sim.pose))
        if sim is not None:
            sim.set_people(track[-1], PERSON_RADIUS, dt)
            for _ in range(5):
                sim.step(0.0, 0.0, dt / 5)
    return np.array(track)


def chair_gap(track, chair=(0.0, 0.0)):
    """Least distance from a person's edge to the (axis-aligned, 1.1 x 0.62) chair at ``chair``."""
    dx = np.maximum(np.abs(track[..., 0] - chair[0]) - 0.55, 0.0)
    dy = np.maximum(np.abs(track[..., 1] - chair[1]) - 0.31, 0.0)
    return float((np.hypot(dx, dy) - PERSON_RADIUS).min())


def test_an_attentive_person_waits_for_the_chair_then_walks_round_it_with_room_to_spare():
    crowd = Crowd([walker(6.0, -20.0)], kinds_of_people=["attentive"])
    first = run(crowd, 5.0)
    # Waiting just short of the chair: within the yield distance, not touching.
    assert 0.5 < first[-1, 0, 0] - 0.55 < 2.1 and abs(first[-1, 0, 1]) < 0.5
    assert crowd.velocity[0][0] > -0.1  # not walking on into it
    rest = run(crowd, 20.0)
    assert rest[-1, 0, 0] < -5.0  # then past the chair and on along the route
    assert chair_gap(np.concatenate([first, rest])) > 0.3


def test_a_person_who_notices_late_passes_close_but_one_who_never_does_walks_into_it():
    late = run(Crowd([walker(6.0, -20.0)], kinds_of_people=["late"]), 15.0)
    assert late[-1, 0, 0] < -5.0 and 0.0 < chair_gap(late) < 0.3
    chair = SimulatedChair(initial_pose=(0.0, 0.0, 0.0))
    never = Crowd([walker(6.0, -20.0)], kinds_of_people=["never"])
    track = run(never, 20.0, sim=chair)
    # They moved into it, once (the brush as they slide round it is the same encounter), not it into them.
    assert chair.person_contacts == {Contact.CHAIR_INTO_PERSON: 0, Contact.PERSON_INTO_CHAIR: 1}
    assert track[-1, 0, 0] < -5.0  # and then went round it


def test_a_chair_that_drives_into_a_person_is_the_one_that_moved():
    chair = SimulatedChair(initial_pose=(0.0, 0.0, 0.0))
    standing = Crowd([Person(np.array([[1.2, 0.0], [1.2, 0.0]]), 0.0, 0.0)], kinds_of_people=["never"])
    for _ in range(40):
        chair.set_people(standing.advance(0.1, chair.pose), PERSON_RADIUS, 0.1)
        for _ in range(5):
            chair.step(0.5, 0.0, 0.02)
    assert chair.person_contacts == {Contact.CHAIR_INTO_PERSON: 1, Contact.PERSON_INTO_CHAIR: 0}


def test_people_pass_each_other_without_walking_through_one_another():
    crowd = Crowd([walker(-6.0, 6.0), walker(6.0, -6.0)], kinds_of_people=["never", "never"])
    track = run(crowd, 12.0, chair=(50.0, 50.0, 0.0))
    gap = np.hypot(*(track[:, 0] - track[:, 1]).T)
    assert gap.min() > 2 * PERSON_RADIUS - 0.05
    assert track[-1, 0, 0] > 4.0 and track[-1, 1, 0] < -4.0


def test_nobody_walks_through_a_wall():
    wall = [[-0.1, 0.1, -3.0, 3.0]]  # a thin wall across x = 0, 6 m long
    crowd = Crowd([walker(-4.0, 4.0, speed=1.0)], walls=wall, kinds_of_people=["attentive"])
    track = run(crowd, 20.0, chair=(50.0, 50.0, 0.0))
    crossed = np.abs(track[:, 0, 0]) < 0.1 + PERSON_RADIUS - 0.05
    assert not (crossed & (np.abs(track[:, 0, 1]) < 3.0)).any()  # round its end, never through it


def test_who_is_attentive_is_drawn_from_the_seed():
    assert kinds(6, 11, 0.5) == kinds(6, 11, 0.5)
    assert kinds(6, 11, 0.0).count("attentive") == 0 and kinds(6, 11, 1.0) == ["attentive"] * 6
    half = kinds(200, 3, 0.5)
    assert 70 < half.count("attentive") < 130 and {"late", "never"} <= set(half)
    with pytest.raises(ValueError, match="attentive_fraction"):
        from lrm_nav.core.settings import check

        check(CrowdSettings(attentive_fraction=1.5))
