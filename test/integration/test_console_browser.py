"""The dispatch console in a real headless browser (Debian's chromium through Playwright) over the simulated
stack, as a nurse uses it: sign in, ask for a transport, watch the chair go on the live map, press STOP and
see it stop, lose the console mid-transport and find the queue and the history all there after its restart,
reset the stop with the token, see the transport reached; and the console publishes no velocity."""

import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
import json

import pytest
import yaml

from lrm_nav.demo.cli import bringup_spec
from lrm_nav.orchestration.process import interrupt_popen
from lrm_nav.sim.world import generate_world
from lrm_nav.sim.world_files import load_layout, write_world

TOKEN = "nurse-station-token-0042"
BAY = (-22.0, -4.0)  # clear ground 4.5 m from triage on seed 1 (test_demo_mission's goal)
CHROMIUM = shutil.which("chromium")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url: str):
    with urllib.request.urlopen(url, timeout=5) as answer:
        return json.loads(answer.read())


def wait_until(what, timeout, every=0.2, why=""):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = what()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s: {why}")


def start_console(tmp_path, port, env):
    log = open(tmp_path / f"console-{time.monotonic_ns()}.log", "w")
    return subprocess.Popen([sys.executable, "-m", "lrm_nav.console.main", "--port", str(port),
                             "--db", str(tmp_path / "console.sqlite"), "--site", str(tmp_path / "site.yaml"),
                             "--board-seconds", "1"], env=env, stdout=log, stderr=subprocess.STDOUT)


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (scripts/install_browser; scripts/test runs it)")
def test_a_nurse_asks_for_a_transport_stops_the_chair_and_resets_it_in_a_browser(tmp_path, ros_domain, ros):
    from playwright.sync_api import sync_playwright

    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "LRM_CONSOLE_TOKEN": TOKEN}
    world = generate_world(1, 1.0, load_layout())
    files = write_world(world, tmp_path / "world")
    spec = bringup_spec(world, files, "noisy_or", [], 0.3, camera_size=(48, 36))
    (tmp_path / "bringup.yaml").write_text(yaml.safe_dump(spec))
    # The console's site: the field hospital with one more named place, a bay near triage, for a short ride.
    layout = load_layout()
    layout["zones"]["bay"] = {"center": list(BAY), "size": [2.0, 2.0]}
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(layout))
    stack = subprocess.Popen([sys.executable, "-m", "lrm_nav.orchestration.bringup", str(tmp_path / "bringup.yaml"),
                              "--quiet", "--logs", str(tmp_path / "logs")], env=env,
                             stdout=open(tmp_path / "bringup.log", "w"), stderr=subprocess.STDOUT)
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    console = start_console(tmp_path, port, env)
    try:
        wait_until(lambda: _answers(url), 60, why="the console's HTTP server")
        # The graph up: a pose and the safety monitor's word reach the console.
        wait_until(lambda: (s := get(f"{url}/api/state"))["pose"] and s["safety"], 120, 0.5,
                   why="the stack's pose and safety state at the console")
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            errors = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url)
            page.wait_for_function("window.lrm.updates > 2 && window.lrm.pose", timeout=20000)
            assert page.locator("#request").is_disabled()  # not signed in: no requests
            page.fill("#token", "not-the-token")
            page.click("#signin")
            page.wait_for_function("document.getElementById('staff-msg').textContent.includes('token')")
            page.fill("#token", TOKEN)
            page.click("#signin")
            page.wait_for_selector("#signed", state="visible")

            page.select_option("#from", "triage")
            page.select_option("#to", "bay")
            page.fill("#patient", "P-0042")
            page.click("#request")
            page.wait_for_function("document.getElementById('request-msg').textContent.includes('queued')")
            first = int(page.inner_text("#request-msg").split("#")[1].split()[0])
            second = _post(url, "/api/transports", {"from": "bay", "to": "triage"})["id"]
            page.wait_for_function(f"document.getElementById('active').dataset.id == '{first}'", timeout=20000)
            start = page.evaluate("window.lrm.pose")
            page.wait_for_function(f"Math.hypot(window.lrm.pose.x - ({start['x']}), window.lrm.pose.y - ({start['y']})) > 0.6",
                                   timeout=60000)  # the chair moves on the live map

            page.click("#stop")
            page.wait_for_function("document.getElementById('safety').dataset.state == 'estop'", timeout=3000)
            time.sleep(0.5)  # braking at emergency_decel from at most 0.8 m/s takes 0.4 s
            held = page.evaluate("window.lrm.pose")
            time.sleep(2.5)
            still = page.evaluate("window.lrm.pose")
            assert math.hypot(still["x"] - held["x"], still["y"] - held["y"]) < 0.05, (held, still)
            assert page.locator("#reset").is_enabled()

            console.send_signal(signal.SIGKILL)  # the console lost mid-transport
            console.wait(10)
            console = start_console(tmp_path, port, env)
            wait_until(lambda: _answers(url), 60, why="the restarted console")
            page.reload()
            page.wait_for_function("window.lrm.updates > 2", timeout=20000)
            page.wait_for_function(f"document.getElementById('active').dataset.id == '{first}'", timeout=10000)
            assert page.locator(f"#queue li[data-id='{second}']").count() == 1
            page.wait_for_selector(f"#history tr[data-id='{first}'][data-state='active']", timeout=10000)
            # Still stopped once the restarted console hears the monitor (its state comes at 1 Hz at least).
            wait_until(lambda: get(f"{url}/api/state")["safety"], 5, why="the monitor's state after the restart")
            assert get(f"{url}/api/state")["estop"]

            page.click("#reset")  # signed in still (the tab's session)
            page.wait_for_function("document.getElementById('safety').dataset.state != 'estop'", timeout=10000)
            page.wait_for_selector(f"#history tr[data-id='{first}'][data-state='reached']", timeout=120000)
            done = _request(url, f"/api/transports/{first}", None, "GET")  # staff see the patient
            assert done["state"] == "reached" and done["patient"] == "P-0042" and done["safety_stops"] >= 1, done
            pose = get(f"{url}/api/state")["pose"]
            assert math.hypot(pose["x"] - BAY[0], pose["y"] - BAY[1]) < 0.6, pose
            page.screenshot(path=str(os.environ.get("LRM_CONSOLE_SCREENSHOT") or tmp_path / "console.png"),
                            full_page=True)

            # The queued one goes next; a cancel ends it.
            wait_until(lambda: get(f"{url}/api/transports/{second}")["state"] == "active", 30,
                       why="the second transport starting")
            _request(url, f"/api/transports/{second}", None, "DELETE")
            assert get(f"{url}/api/transports/{second}")["state"] == "cancelled"
            assert not errors, errors
            browser.close()
        # No path around the safety monitor: the console publishes no command a base or the monitor obeys.
        for topic in ("/cmd_vel", "/cmd_vel_nav"):
            names = {info.node_name for info in ros.node.get_publishers_info_by_topic(topic)}
            assert "lrm_console" not in names, (topic, names)
        assert "lrm_console" in {info.node_name for info in ros.node.get_publishers_info_by_topic("/lrm/estop")}
    finally:
        interrupt_popen(console, stack, timeout=20.0)
        for log in sorted(tmp_path.glob("console-*.log")) + [tmp_path / "bringup.log"]:
            print(f"---- {log.name} ----\n{log.read_text()[-3000:]}")


def _answers(url: str) -> bool:
    try:
        get(f"{url}/api/places")
        return True
    except OSError:
        return False


def _request(url: str, path: str, body, method: str):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url + path, data=data, method=method,
                                 headers={"Authorization": f"Bearer {TOKEN}", "Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as answer:
        return json.loads(answer.read())


def _post(url: str, path: str, body):
    return _request(url, path, body, "POST")
