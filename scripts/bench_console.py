"""Benchmark of the dispatch console over the demo's simulated stack (``scripts/demo --console``'s graph).

One headless chromium page (Debian's, through Playwright) stays open on the console for ``--minutes``
(default 10) while transports go on between the site's places (a new one queued whenever the queue is
empty). Every ``--every`` s it samples the page's JavaScript heap (after a collection), the chromium
renderer's and the console server's resident memory, and the page's latencies: each pose's age when the
page drew it, from its /odom stamp (the localiser's /lrm/pose keeps the stamp of the odometry it carries) to
the page's clock (one machine, one clock). Prints the median and 95th-percentile latency, the page's rate of
full updates against the 5 Hz asked, and each memory's last sample beside its first (the reference), as
the ratio. Run through scripts/bench_console.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import secrets
import shutil
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import yaml

from lrm_nav.demo.cli import bringup_spec
from lrm_nav.io.config import load_stack
from lrm_nav.orchestration.process import interrupt_popen
from lrm_nav.sim.world import generate_world
from lrm_nav.sim.world_files import load_layout, write_world

WARM_UP = 120.0  # s: memory is compared from this sample on
PLACES = ("triage", "staging", "module_a", "module_b", "module_c", "module_d", "discharge")


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def renderer_pids() -> list:
    """chromium's renderer processes (the page's)."""
    out = subprocess.run(["pgrep", "-f", "type=renderer"], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def call(url, method="GET", body=None, token=None):
    headers = {"Content-Type": "application/json"}
    if token:
        headers["Authorization"] = f"Bearer {token}"
    req = urllib.request.Request(url, method=method, headers=headers,
                                 data=None if body is None else json.dumps(body).encode())
    with urllib.request.urlopen(req, timeout=5) as answer:
        return json.loads(answer.read())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--every", type=float, default=30.0, help="seconds between samples")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="out/bench_console")
    parser.add_argument("--screenshot", default=None, help="write a screenshot of the page here mid-run")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    world = generate_world(args.seed, 1.0, load_layout())
    files = write_world(world, out / "world")
    spec = bringup_spec(world, files, "noisy_or", [], load_stack().fusion.fusion.window.resolution)
    (out / "bringup.yaml").write_text(yaml.safe_dump(spec))
    token = secrets.token_urlsafe(16)
    env = {**os.environ, "LRM_CONSOLE_TOKEN": token}
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}"
    stack = subprocess.Popen([sys.executable, "-m", "lrm_nav.orchestration.bringup", str(out / "bringup.yaml"),
                              "--quiet", "--logs", str(out / "logs")], env=env,
                             stdout=open(out / "bringup.log", "w"), stderr=subprocess.STDOUT)
    console = subprocess.Popen([sys.executable, "-m", "lrm_nav.console.main", "--port", str(port),
                                "--db", str(out / "console.sqlite")], env=env,
                               stdout=open(out / "console.log", "w"), stderr=subprocess.STDOUT)
    rng = random.Random(args.seed)
    samples = []
    try:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            try:
                state = call(f"{url}/api/state")
                if state["pose"] and state["safety"]:
                    break
            except OSError:
                pass
            time.sleep(1.0)
        else:
            raise SystemExit("bench_console: the stack did not come up in 120 s (see out/bench_console)")
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=shutil.which("chromium"), headless=True,
                                                 args=["--no-sandbox", "--enable-precise-memory-info",
                                                       "--js-flags=--expose-gc"])
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.goto(url)
            page.wait_for_function("window.lrm.updates > 2", timeout=20000)
            begun = time.monotonic()
            here = "triage"
            shot = False
            while time.monotonic() - begun < args.minutes * 60.0:
                state = call(f"{url}/api/state")
                if not state["queue"] and state["mission"] is None:
                    to = rng.choice([p for p in PLACES if p != here])
                    call(f"{url}/api/transports", "POST", {"from": here, "to": to}, token)
                    here = to
                time.sleep(1.0)
                if args.screenshot and not shot and state["mission"] and time.monotonic() - begun > 60:
                    page.screenshot(path=args.screenshot)
                    shot = True
                if time.monotonic() - begun >= len(samples) * args.every:
                    page.evaluate("window.gc && window.gc()")
                    heap = page.evaluate("performance.memory.usedJSHeapSize") / 1e6
                    latencies = page.evaluate("window.lrm.drain()")
                    samples.append({"t": round(time.monotonic() - begun, 1), "heap_mb": round(heap, 2),
                                    "renderer_mb": round(sum(rss_mb(p) for p in renderer_pids()), 1),
                                    "server_mb": round(rss_mb(console.pid), 1),
                                    "updates": page.evaluate("window.lrm.updates"), "latencies": latencies})
                    print(f"{samples[-1]['t']:7.1f} s  heap {heap:6.2f} MB  renderer {samples[-1]['renderer_mb']:7.1f} MB"
                          f"  server {samples[-1]['server_mb']:6.1f} MB  updates {samples[-1]['updates']}", flush=True)
            ran = time.monotonic() - begun
            updates = page.evaluate("window.lrm.updates")
            browser.close()
        history = call(f"{url}/api/transports?limit=1000")
    finally:
        interrupt_popen(console, stack, timeout=20.0)
    latencies = [x for s in samples for x in s["latencies"]]
    latencies.sort()
    p95 = latencies[int(0.95 * (len(latencies) - 1))] if latencies else float("nan")
    print(f"\nconsole over {ran / 60:.1f} min (seed {args.seed}, the demo's stack and cameras):")
    print(f"  pose latency /odom -> page: median {1000 * statistics.median(latencies):.0f} ms, "
          f"p95 {1000 * p95:.0f} ms over {len(latencies)} poses (target: median under 200 ms)")
    print(f"  full updates: {updates / ran:.2f} Hz (asked 5)")
    # The reference: the sample after WARM_UP s (V8's compiled code and caches settle over the first minutes
    # of a page; a leak goes on growing after it); the first sample after the page's load beside it.
    settled = next((x for x in samples if x["t"] >= WARM_UP), samples[0])
    first_load = samples[1] if len(samples) > 2 else samples[0]
    for key in ("heap_mb", "renderer_mb", "server_mb"):
        first, last = settled[key], samples[-1][key]
        print(f"  {key:12s} at {first_load['t']:.0f} s {first_load[key]:8.2f}, at {settled['t']:.0f} s {first:8.2f}, "
              f"at {samples[-1]['t']:.0f} s {last:8.2f}: ratio to {settled['t']:.0f} s {last / first:.3f} "
              f"(target under 1.10)")
    outcomes = {}
    for t in history:
        outcomes[t["state"]] = outcomes.get(t["state"], 0) + 1
    print(f"  transports: {outcomes}")
    (out / "bench_console.json").write_text(json.dumps({"samples": [{k: v for k, v in s.items() if k != "latencies"}
                                                                    for s in samples],
                                                        "latency_ms_median": 1000 * statistics.median(latencies),
                                                        "latency_ms_p95": 1000 * p95, "updates_hz": updates / ran,
                                                        "transports": outcomes}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
