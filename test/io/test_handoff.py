"""The hand-off between a camera layer's threads: the newest item per camera, replacements counted, a
waiting stage woken when the node stops."""

import threading
import time

from lrm_nav.io.handoff import NewestPerKey


def test_take_gives_the_newest_item_of_each_key_once_and_counts_what_was_replaced():
    handoff = NewestPerKey()
    handoff.put("cam_left", 1)
    handoff.put("cam_right", 10)
    handoff.put("cam_left", 2)  # before the stage took the first: the newer frame wins
    assert handoff.take() == {"cam_left": 2, "cam_right": 10}
    assert handoff.replaced == 1
    handoff.put("cam_right", 11)
    assert handoff.take() == {"cam_right": 11}  # only what came since
    assert handoff.replaced == 1


def test_take_waits_for_an_item_and_close_wakes_it_with_none():
    handoff = NewestPerKey()
    got = []
    stage = threading.Thread(target=lambda: got.extend([handoff.take(), handoff.take()]))
    stage.start()
    time.sleep(0.05)
    assert got == []  # nothing put yet: the stage waits
    handoff.put("cam", "frame")
    time.sleep(0.05)
    handoff.close()
    stage.join(timeout=2.0)
    assert not stage.is_alive()
    assert got == [{"cam": "frame"}, None]
    handoff.put("cam", "late")
    assert handoff.take() is None  # closed stays closed
