"""The dispatch console without a stack: its store (queue order, nothing lost over a reopen, CSV), its
dispatcher (legs through doors, cancel, going on after a restart, held by the emergency stop) and its API
(the token, bad input answered 4xx with nothing changed). The page over the real stack is
test/integration/test_console_browser.py."""

import csv
import io
import threading
import time

import pytest
from fastapi.testclient import TestClient

from lrm_nav.console.app import MAX_BODY, MAX_QUEUE, RATE, create_app
from lrm_nav.console.dispatcher import DispatchSettings, Dispatcher
from lrm_nav.console.main import choose_token
from lrm_nav.console.site import Site
from lrm_nav.console.store import ABORTED, ACTIVE, CANCELLED, QUEUED, REACHED, TransportStore
from lrm_nav.orchestration.process import wait_for
from lrm_nav.core.mission import MissionOutcome
from lrm_nav.sim.world_files import load_layout

TOKEN = "a-staff-token-for-tests"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


class StackStandIn:
    """What the app asks of the stack, recorded: the stops and resets it was sent (the real link is
    ros_link.StackLink, met over DDS in the browser test)."""

    def __init__(self):
        self.pose, self.pose_seq = {"x": -24.0, "y": 0.0, "yaw": 0.0, "stamp": time.time()}, 1
        self.stops, self.resets, self.stopped = 0, 0, False

    def live(self):
        return {"pose": self.pose, "safety": {"state": "estop" if self.stopped else "clear"},
                "safety_words": "clear", "estop": self.stopped, "mission_status": None, "feedback": None}

    def where(self):
        return self.pose["x"], self.pose["y"]

    def estop(self):
        self.stops += 1
        self.stopped = True
        return 1  # subscribers that heard it

    def reset(self):
        self.resets += 1
        self.stopped = False
        return True, "emergency stop cleared"

    def latched(self):
        return self.stopped


@pytest.fixture
def site():
    return Site(load_layout())


@pytest.fixture
def store(tmp_path):
    s = TransportStore(tmp_path / "console.sqlite")
    yield s
    s.close()


@pytest.fixture
def client(store, site):
    link = StackStandIn()
    app = create_app(store, site, link, TOKEN)
    with TestClient(app) as c:
        c.link = link
        yield c


def test_the_queue_goes_by_priority_then_first_come_and_a_reopen_loses_nothing(tmp_path):
    path = tmp_path / "console.sqlite"
    store = TransportStore(path)
    first = store.add("triage", "module_a")
    urgent = store.add("triage", "module_b", priority=5)
    second = store.add("staging", "module_c")
    assert [t.id for t in store.queue()] == [urgent.id, first.id, second.id]
    assert store.start(urgent.id) and not store.start(urgent.id)
    store.set_leg(urgent.id, "to destination")
    assert store.finish(first.id, CANCELLED, "cancelled by staff")
    assert not store.finish(first.id, REACHED, "too late")  # an ended transport stays as it ended
    store.count(urgent.id, contacts=1, safety_stops=2)
    store.close()  # as a crash would leave it: every change was committed when made

    again = TransportStore(path)
    active = again.active()
    assert active.id == urgent.id and active.state == ACTIVE and active.leg == "to destination"
    assert (active.contacts, active.safety_stops) == (1, 2)
    assert [t.id for t in again.queue()] == [second.id]
    assert again.get(first.id).state == CANCELLED
    rows = list(csv.DictReader(io.StringIO(again.csv())))
    assert [int(r["id"]) for r in rows] == [first.id, urgent.id, second.id]
    assert rows[1]["from"] == "triage" and rows[1]["to"] == "module_b" and rows[1]["safety_stops"] == "2"
    assert again._db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    again.close()


def test_a_leg_leaves_a_tent_by_its_door_and_enters_the_next_by_its_own(site):
    inside_a = site.point("module_a")
    assert site.leg(inside_a, "module_d") == ["module_a_door", "module_d_door", "module_d"]
    assert site.leg(site.point("triage"), "module_b") == ["module_b_door", "module_b"]
    assert site.leg(site.point("triage"), "triage") == []  # already there
    assert site.leg(site.point("module_a_door"), "module_a") == ["module_a_door", "module_a"]
    assert site.leg(inside_a, "staging") == ["module_a_door", "staging"]


class ScriptedChair:
    """A drive(goals, timeout, should_stop) that moves the chair to each leg's last goal after ``seconds``,
    or ends as ``outcome`` says; it stops at once when asked to."""

    def __init__(self, site, seconds=0.05):
        self.site, self.seconds, self.here = site, seconds, site.point("triage")
        self.legs, self.outcome = [], (MissionOutcome.REACHED, "all goals reached")

    def drive(self, goals, timeout, should_stop):
        self.legs.append(list(goals))
        end = time.monotonic() + self.seconds
        while time.monotonic() < end:
            if should_stop():
                return MissionOutcome.STOPPED, "stopped"
            time.sleep(0.01)
        if self.outcome[0] is MissionOutcome.REACHED:
            self.here = self.site.point(goals[-1])
        return self.outcome

    def where(self):
        return self.here


def test_the_dispatcher_drives_each_transport_to_its_pickup_then_its_destination(store, site):
    chair = ScriptedChair(site)
    held = {"why": "emergency stop"}
    dispatcher = Dispatcher(store, site, chair.drive, chair.where, held=lambda: held["why"],
                            settings=DispatchSettings(board_s=0.05), say=lambda _: None).start()
    try:
        one = store.add("module_a", "module_d")
        time.sleep(0.5)
        assert store.get(one.id).state == QUEUED and not chair.legs  # held: nothing starts under a stop
        held["why"] = ""
        assert wait_for(lambda: store.get(one.id).state == REACHED, 5.0)
        assert chair.legs == [["module_a_door", "module_a"], ["module_a_door", "module_d_door", "module_d"]]
        chair.outcome = (MissionOutcome.ABORTED, "the route is blocked")
        two = store.add("module_d", "discharge")
        assert wait_for(lambda: store.get(two.id).state == ABORTED, 5.0)
        assert "the route is blocked" in store.get(two.id).reason
    finally:
        dispatcher.close()


def test_a_cancel_stops_the_leg_under_way_and_a_restart_goes_on_from_its_leg(store, site):
    chair = ScriptedChair(site, seconds=30.0)
    dispatcher = Dispatcher(store, site, chair.drive, chair.where, settings=DispatchSettings(board_s=0.0),
                            say=lambda _: None).start()
    try:
        one = store.add("triage", "module_b")
        assert wait_for(lambda: len(chair.legs) == 1, 5.0)
        assert dispatcher.cancel(one.id)
        assert wait_for(lambda: not dispatcher.current_goals, 5.0)  # the leg's drive returned: the goal was cancelled
        assert store.get(one.id).state == CANCELLED
        two = store.add("triage", "module_c")
        assert wait_for(lambda: len(chair.legs) == 2, 5.0)
    finally:
        dispatcher.close()  # as a console stopping mid-transport: it stays active
    assert store.get(two.id).state == ACTIVE
    chair.seconds = 0.05
    again = Dispatcher(store, site, chair.drive, chair.where, settings=DispatchSettings(board_s=0.0),
                       say=lambda _: None).start()
    try:
        assert wait_for(lambda: store.get(two.id).state == REACHED, 5.0)
        assert chair.legs[-1] == ["module_c_door", "module_c"]
    finally:
        again.close()


def test_what_moves_or_clears_the_chair_needs_the_token_and_a_stop_needs_none(client, store):
    body = {"from": "triage", "to": "module_a"}
    assert client.post("/api/transports", json=body).status_code == 401
    assert client.post("/api/transports", json=body, headers={"Authorization": "Bearer wrong"}).status_code == 401
    assert store.queue() == []
    made = client.post("/api/transports", json={**body, "patient": "P-0042", "priority": 5}, headers=AUTH)
    assert made.status_code == 201
    tid = made.json()["id"]
    got = client.get(f"/api/transports/{tid}", headers=AUTH).json()
    assert (got["from"], got["to"], got["state"], got["patient"]) == ("triage", "module_a", "queued", "P-0042")
    # Whoever asks without the token sees the transport, not the patient.
    assert client.get(f"/api/transports/{tid}").json()["patient"] == "(sign in to see)"
    assert client.get("/api/transports").json()[0]["patient"] == "(sign in to see)"
    assert client.get("/api/state").json()["queue"][0]["patient"] == "(sign in to see)"
    assert client.get("/api/transports.csv").status_code == 401
    assert "P-0042" in client.get("/api/transports.csv", headers=AUTH).text
    assert client.delete(f"/api/transports/{tid}").status_code == 401
    assert store.get(tid).state == QUEUED
    assert client.post("/api/estop").status_code == 200 and client.link.stops == 1
    assert client.post("/api/estop/reset").status_code == 401 and client.link.resets == 0
    assert client.post("/api/estop/reset", headers=AUTH).json()["estop"] is False
    assert client.get("/api/auth", headers=AUTH).status_code == 200
    assert client.delete(f"/api/transports/{tid}", headers=AUTH).json()["state"] == "cancelled"
    assert client.delete(f"/api/transports/{tid}", headers=AUTH).status_code == 409
    state = client.get("/api/state").json()
    assert state["queue"] == [] and state["pose"]["x"] == -24.0
    assert [p["name"] for p in client.get("/api/places").json()][:3] == ["staging", "triage", "discharge"]
    assert "/api/transports" in client.get("/openapi.json").json()["paths"]


@pytest.mark.parametrize("body, status, words", [
    ('{"from": "triage", "to": ', 422, "json"),
    ('{"from": "triage", "to": "the moon"}', 400, "unknown place"),
    ('{"from": "triage", "to": "triage"}', 400, "same place"),
    ('{"from": "triage", "to": "module_a", "priority": 99}', 422, "less than or equal"),
    ('{"from": "triage", "to": "module_a", "drive": [1, 0]}', 422, "extra"),
    ('{"from": "triage"}', 422, "missing"),
    ('[1, 2, 3]', 422, ""),
    ('{"from": "triage", "to": "module_a", "patient": "' + "x" * 100 + '"}', 422, "at most 64"),
    ('{"from": "triage", "to": "module_a", "priority": true}', 422, "integer"),
    ('{"from": "triage", "to": "module_a", "priority": 1.5}', 422, "integer"),
])
def test_bad_requests_get_a_4xx_with_the_reason_and_change_nothing(client, store, body, status, words):
    answer = client.post("/api/transports", content=body, headers={**AUTH, "Content-Type": "application/json"})
    assert answer.status_code == status, answer.text
    assert words in answer.text.lower()
    assert store.history() == []


def test_huge_bodies_and_floods_are_refused(client, store):
    huge = '{"from": "triage", "to": "module_a", "patient": "' + "x" * MAX_BODY + '"}'
    answer = client.post("/api/transports", content=huge, headers={**AUTH, "Content-Type": "application/json"})
    assert answer.status_code == 413
    # Without a Content-Length (chunked), counted as it arrives.
    chunks = (huge[i:i + 512].encode() for i in range(0, len(huge), 512))
    answer = client.post("/api/transports", content=chunks, headers={**AUTH, "Content-Type": "application/json"})
    assert answer.status_code == 413
    codes = [client.post("/api/transports", json={"from": "triage", "to": "module_a"}, headers=AUTH).status_code
             for _ in range(RATE[0] + 5)]
    assert codes.count(201) == RATE[0] and codes[RATE[0]:] == [429] * 5  # (the 413s never reached a route)
    assert len(store.history()) == codes.count(201) <= MAX_QUEUE
    # A flood never locks STOP out.
    assert client.post("/api/estop").status_code == 200 and client.link.stops == 1
    assert client.get("/api/transports/99999999999999999999").status_code == 422
    assert client.delete("/api/transports/0", headers=AUTH).status_code in (422, 429)


def test_the_queue_has_a_bound(store, site):
    app = create_app(store, site, StackStandIn(), TOKEN)
    for _ in range(MAX_QUEUE):
        store.add("triage", "module_a")
    with TestClient(app) as c:
        answer = c.post("/api/transports", json={"from": "triage", "to": "module_a"}, headers=AUTH)
    assert answer.status_code == 409 and "full" in answer.json()["detail"]


def test_a_lan_address_needs_a_configured_token():
    token, why = choose_token("0.0.0.0", None)
    assert token is None and "token" in why
    assert choose_token("192.168.1.20", "short")[0] is None
    assert choose_token("192.168.1.20", TOKEN) == (TOKEN, "")
    made, _ = choose_token("127.0.0.1", None)
    assert made and len(made) >= 16 and made != choose_token("127.0.0.1", None)[0]


def test_the_live_socket_sends_the_map_then_the_state(client):
    with client.websocket_connect("/ws") as ws:
        first = ws.receive_json()
        assert first["type"] == "map" and {p["name"] for p in first["map"]["places"]} >= {"triage", "module_a"}
        second = ws.receive_json()
        assert second["type"] == "state" and second["state"]["pose"]["x"] == -24.0


def test_the_store_takes_writes_from_two_threads(store):
    def add_many():
        for _ in range(50):
            store.add("triage", "module_a")

    threads = [threading.Thread(target=add_many) for _ in range(2)]
    [t.start() for t in threads]
    [t.join() for t in threads]
    assert len(store.history()) == 100 and len({t.id for t in store.history()}) == 100


def test_the_monitor_in_words():
    from lrm_nav.console.ros_link import safety_words

    assert safety_words(None) == "no word from the safety monitor"
    assert safety_words({"state": "clear", "reason": "clear"}) == "clear"
    words = safety_words({"state": "stop", "nearest_m": 0.123, "reason": "obstacle within stop_distance 0.15 m"})
    assert words == "stopped: nearest 0.12 m away (obstacle within stop_distance 0.15 m)"
    assert safety_words({"state": "estop", "reason": "emergency stop latched"}).startswith("emergency stop")


def test_a_stop_nobody_hears_is_said_and_a_nan_does_not_break_the_state(store, site):
    link = StackStandIn()
    link.estop = lambda: 0  # published, but no safety monitor or base subscribes
    link.pose = {"x": float("nan"), "y": 0.0, "yaw": 0.0, "stamp": 0.0}
    with TestClient(create_app(store, site, link, TOKEN)) as c:
        answer = c.post("/api/estop")
        assert answer.status_code == 503 and "no node hears it" in answer.json()["detail"]
        assert c.get("/api/state").json()["pose"]["x"] is None


def test_only_the_consoles_own_names_are_answered_on_loopback(store, site):
    app = create_app(store, site, StackStandIn(), TOKEN, allowed_hosts=["127.0.0.1", "localhost"])
    with TestClient(app, base_url="http://127.0.0.1:8080") as c:
        assert c.get("/api/places").status_code == 200
        assert c.get("/api/places", headers={"Host": "evil.example:8080"}).status_code == 400


def test_an_emergency_stop_pauses_the_transport_and_the_reset_goes_on_with_it(store, site):
    chair = ScriptedChair(site, seconds=0.6)
    held = {"why": ""}
    dispatcher = Dispatcher(store, site, chair.drive, chair.where, held=lambda: held["why"],
                            settings=DispatchSettings(board_s=0.0), say=lambda _: None).start()
    try:
        one = store.add("triage", "module_b")
        assert wait_for(lambda: len(chair.legs) == 1, 5.0)
        held["why"] = "emergency stop"  # mid-leg: the goal is cancelled, the transport waits
        time.sleep(1.0)
        assert store.get(one.id).state == ACTIVE and len(chair.legs) == 1
        held["why"] = ""
        assert wait_for(lambda: store.get(one.id).state == REACHED, 5.0)
        assert chair.legs == [["module_b_door", "module_b"], ["module_b_door", "module_b"]]  # driven again
    finally:
        dispatcher.close()


def test_nothing_starts_before_the_stack_is_heard(store, site):
    chair = ScriptedChair(site)
    heard = {"yet": False}
    dispatcher = Dispatcher(store, site, chair.drive, chair.where, ready=lambda: heard["yet"],
                            settings=DispatchSettings(board_s=0.0), say=lambda _: None).start()
    try:
        one = store.add("triage", "module_a")
        time.sleep(0.5)
        assert store.get(one.id).state == QUEUED and not chair.legs
        heard["yet"] = True
        assert wait_for(lambda: store.get(one.id).state == REACHED, 5.0)
    finally:
        dispatcher.close()


def test_the_time_left_counts_the_goals_ahead_and_the_boarding(store, site):
    from lrm_nav.console.app import eta_seconds

    class Link(StackStandIn):
        status, feedback = None, None

        def live(self):
            return {**super().live(), "mission_status": self.status, "feedback": self.feedback}

    link = Link()
    dispatcher = Dispatcher(store, site, lambda *a: None, link.where, settings=DispatchSettings(board_s=5.0))
    one = store.add("triage", "module_a")
    store.start(one.id)
    transport = store.get(one.id)
    dispatcher.current_goals = ["module_a_door", "module_a"]  # the pickup is here: straight to the module
    speed = 0.5
    straight = site.length((-24.0, 0.0), ["module_a_door", "module_a"])
    assert eta_seconds(link, dispatcher, transport, speed) == round(5.0 + straight / speed, 1)
    # The controller's estimate for the goal under way, the rest at the speed.
    link.status = {"goal": list(site.point("module_a_door"))}
    link.feedback = {"time_remaining": 20.0, "distance_remaining": 9.0}
    rest = site.length(None, ["module_a_door", "module_a"])
    assert eta_seconds(link, dispatcher, transport, speed) == round(5.0 + 20.0 + rest / speed, 1)
    link.status = {"goal": list(site.point("module_a"))}  # on the last goal: only its estimate
    assert eta_seconds(link, dispatcher, transport, speed) == round(5.0 + 20.0, 1)


def test_a_stop_is_released_only_by_the_console_that_pressed_it(store):
    from lrm_nav.console.ros_link import StackLink

    sent = []

    class Publisher:
        def publish(self, msg):
            sent.append(msg.data)

        def get_subscription_count(self):
            return 2

    class Response:
        success, message = True, "emergency stop cleared"

    class Future:
        def done(self):
            return True

        def result(self):
            return Response()

    class Client:
        def wait_for_service(self, timeout_sec):
            return True

        def call_async(self, request):
            return Future()

    class Bool:
        def __init__(self, data):
            self.data = data

    class Trigger:
        Request = object

    def pressed(value=None):  # the store's flag, as lrm_console keeps it
        if value is not None:
            store.flag("estop_pressed", "1" if value else "")
        return store.flag("estop_pressed") == "1"

    link = StackLink.__new__(StackLink)  # its channels alone, without a node
    link.estop_pub, link.reset_client, link._bool, link._trigger, link._pressed = (Publisher(), Client(), Bool,
                                                                                  Trigger, pressed)
    link.estop_at = 0.0
    assert link.reset() == (True, "emergency stop cleared") and sent == []  # a button's stop: not released here
    assert link.estop() == 2 and sent == [True] * 3 and pressed()
    assert link.reset()[0] and sent[-1] is False and not pressed()
