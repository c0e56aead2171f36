"""The soak run (``scripts/demo --soak MINUTES``): the demo's node graph carrying missions without end.

Each mission goes from where the chair is to a place drawn from the site's named places (triage, staging,
discharge, the modules; into or out of a module through its door), people walking, ``--chaos`` allowed on
top, until the time is up (the mission under way then is finished). Every 10 s it samples each node's
resident memory and CPU from ``/proc`` and the rate of each layer, the fused map and ``/cmd_vel``; at the
end it writes ``soak.json`` (docs/INTERFACES.md, "The soak run"), ``soak.md`` and ``soak.png``.
"""

from __future__ import annotations

import json
import math
import os
import random
import threading
import time
from pathlib import Path

from lrm_nav.core.mission import MissionOutcome, stall_count
from lrm_nav.sim.chair import Contact

SAMPLE_PERIOD = 10.0  # s between samples
MAX_SAMPLES = 8640  # per series: a day at 10 s; past it every other sample is dropped (the bound)
RATE_TOPICS = ("/lrm/risk/slope", "/lrm/risk/terrain", "/lrm/risk/static", "/lrm/risk/dynamic", "/lrm/risk/fused",
               "/cmd_vel")
LATCHED_TOPICS = ("/lrm/risk/slope", "/lrm/risk/static")  # published once on activation: no rate to hold
ZONES = ("triage", "staging", "discharge")
# Targets of the soak (issue 26): memory growth after the first sixth of the run (10 of 60 min), and the
# change of each live rate from the start of the run to its end.
MAX_MEMORY_GROWTH = 0.10
MAX_RATE_CHANGE = 0.10
WARM_UP = 60.0  # s: a restarted node's first minute (imports, numba caches, first frames) is not growth
HARNESS = "lrm_bringup"  # the bring-up's own process: the lifecycle manager, the mission runner, the recorder


def bounded_append(series: list, sample) -> None:
    """Append ``sample``; past MAX_SAMPLES, halve the series' resolution (keep every other one)."""
    series.append(sample)
    if len(series) > MAX_SAMPLES:
        del series[1::2]


class SoakPlan:
    """Draws the missions: from where the chair is to another named place, until ``minutes`` have passed
    since ``begin``. Keeps one small summary per mission (``missions``), the soak's record."""

    def __init__(self, world, minutes: float, seed: int, start_place: str, recorder=None):
        self.world = world
        self.minutes = float(minutes)
        self.rng = random.Random(seed)
        self.modules = [t.name for t in world.tents]
        self.places = [*ZONES, *self.modules]
        self.here = start_place  # the place the chair is at; None after a failed mission (it is where it stopped)
        self.recorder = recorder
        self.missions: list = []
        self.t0 = None
        self._current = None

    def begin(self) -> None:
        self.t0 = time.monotonic()

    def elapsed(self) -> float:
        return 0.0 if self.t0 is None else time.monotonic() - self.t0

    def where(self, pose) -> str:
        """The chair's place after a failed mission: the module it is in, else its position as text."""
        if pose is None:
            return "unknown"
        x, y = pose[1], pose[2]
        for tent in self.world.tents:
            if tent.contains(x, y):
                return tent.name
        return f"({x:.1f}, {y:.1f})"

    def next(self, pose):
        if self.t0 is None:
            self.begin()
        if self.elapsed() >= self.minutes * 60.0:
            return None
        here = self.here if self.here is not None else self.where(pose)
        to = self.rng.choice([p for p in self.places if p != here])
        goals = ([f"{here}_door"] if here in self.modules else []) + ([f"{to}_door", to] if to in self.modules else [to])
        if pose is not None:
            points = [(pose[1], pose[2])]
        else:  # no /odom heard yet: the chair is where the last mission ended, or at the start
            points = [self.world.place(here)] if here in self.places else []
        points += [self.world.place(g) for g in goals]
        length = sum(math.dist(a, b) for a, b in zip(points[:-1], points[1:]))
        # The chair's cruise is about 0.5-0.8 m/s; room for detours, people and recoveries.
        timeout = round(60.0 + 4.0 * length, 0)
        self._current = (here, to, self.elapsed())
        return f"soak {len(self.missions) + 1}: {here} -> {to}", {"goals": goals, "timeout": timeout}

    def done(self, result) -> None:
        here, to, started = self._current
        # The contract's outcomes: a mission stopped by Ctrl-C or a lost node is an abort, with its reason
        # (and one the stack believed reached, its chair off the goal, is "missed").
        outcome = MissionOutcome.ABORTED if result.outcome is MissionOutcome.STOPPED else result.outcome
        entry = {"from": here, "to": to, "outcome": outcome.value, "reason": result.reason,
                 "time_s": round(result.ended - result.started, 1), "started_s": round(started, 1),
                 "stalls": stall_count(result.recoveries), "recoveries": len(result.recoveries)}
        if self.recorder is not None and self.recorder.rows:
            row = self.recorder.rows.pop()  # the recorder's measures of this mission, not kept there
            entry.update({key: row[key] for key in ("path_m", "min_clearance_m", "safety_stops", "accel_p95",
                                                   "jerk_p95", "jerk_p95_away", "pose_ate_m", "pose_max_m",
                                                   *(kind.value for kind in Contact))})
        self.missions.append(entry)
        self.here = to if result.reached else None


def _proc_sample(pid: int):
    """(resident MB, CPU seconds used) of process ``pid`` from /proc, or None if it is gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    rss_kb = next((int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS:")), 0)
    ticks = int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15 of stat)
    return rss_kb / 1024.0, ticks / os.sysconf("SC_CLK_TCK")


class SoakSampler:
    """Every SAMPLE_PERIOD s: each node's RSS and CPU (cores used since the last sample of the same
    process), and the rate of RATE_TOPICS counted by raw subscriptions (no message is deserialised)."""

    def __init__(self, node, manager, plan: SoakPlan):
        from nav_msgs.msg import OccupancyGrid
        from geometry_msgs.msg import Twist

        from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS

        self.procs = manager.procs
        self.manager = manager
        self.plan = plan
        plan.begin()
        # Beyond the contract's rss_mb and cpu: "lives", the time each process of the node was first sampled
        # (a node restarted by chaos starts a new life; its memory is judged in its latest one).
        self.nodes = {name: {"rss_mb": [], "cpu": [], "lives": []} for name in [*self.procs, HARNESS]}
        self._pid: dict = {}
        self.rates = {topic: [] for topic in RATE_TOPICS}
        self._counts = dict.fromkeys(RATE_TOPICS, 0)
        self._counted = dict.fromkeys(RATE_TOPICS, 0)
        self._last_cpu: dict = {}  # name -> (pid, cpu s, t)
        self._last_t = 0.0
        for topic in RATE_TOPICS:
            msg_type = Twist if topic == "/cmd_vel" else OccupancyGrid
            qos = LATCHED_QOS if topic in LATCHED_TOPICS else LIVE_QOS
            node.create_subscription(msg_type, topic, lambda _m, t=topic: self._count(t), qos, raw=True)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _count(self, topic) -> None:
        self._counts[topic] += 1

    def _pids(self) -> dict:
        pids = {name: proc.proc.pid for name, proc in self.procs.items() if proc.alive()}
        pids[HARNESS] = os.getpid()
        return pids

    def sample(self) -> None:
        t = self.plan.elapsed()
        for name, pid in self._pids().items():
            got = _proc_sample(pid)
            if got is None:
                continue
            rss, cpu = got
            if self._pid.get(name) != pid:
                self._pid[name] = pid
                bounded_append(self.nodes[name]["lives"], round(t, 1))
            bounded_append(self.nodes[name]["rss_mb"], [round(t, 1), round(rss, 1)])
            last = self._last_cpu.get(name)
            if last is not None and last[0] == pid and t > last[2]:
                bounded_append(self.nodes[name]["cpu"], [round(t, 1), round((cpu - last[1]) / (t - last[2]), 3)])
            self._last_cpu[name] = (pid, cpu, t)
        dt = t - self._last_t
        if dt > 0:
            for topic in RATE_TOPICS:
                count = self._counts[topic]
                bounded_append(self.rates[topic], [round(t, 1), round((count - self._counted[topic]) / dt, 2)])
                self._counted[topic] = count
        self._last_t = t

    def _run(self) -> None:
        while not self._stop.wait(SAMPLE_PERIOD):
            self.sample()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


def folder_mb(path) -> float:
    path = Path(path)
    if not path.exists():
        return 0.0
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) / 1e6


def soak_report(plan: SoakPlan, sampler: SoakSampler | None, contacts: tuple, logs, recording, restarts: dict,
                outages: list, outage_count: int | None = None) -> dict:
    """soak.json's content (docs/INTERFACES.md, "The soak run"), plus restarts, outages and log size per node."""
    logs = Path(logs)
    return {
        "minutes": plan.minutes,
        "ran_s": round(plan.elapsed(), 1),
        "nodes": sampler.nodes if sampler else {},
        "rates_hz": sampler.rates if sampler else {},
        "missions": plan.missions,
        "contacts": {kind.value: int(n) for kind, n in zip(Contact, list(contacts) + [0] * len(Contact))},
        "disk_mb": {"logs": round(folder_mb(logs), 3), "recording": round(folder_mb(recording), 3)},
        "log_mb": {p.stem: round(p.stat().st_size / 1e6, 3) for p in sorted(logs.glob("*.log"))},
        "restarts": restarts,
        "outage_count": outage_count if outage_count is not None else len(outages),
        "outages": [{"node": o.node, "why": o.why, "held_s": None if o.held is None else round(o.held, 1)}
                    for o in outages],  # the newest the lifecycle manager keeps (lifecycle_manager.KEEP_OUTAGES)
    }


def value_at(series, t: float):
    """The series' value at the first sample at or after ``t`` (the last one if none)."""
    for when, value in series:
        if when >= t:
            return value
    return series[-1][1] if series else None


def window_mean(series, start: float, end: float):
    values = [v for t, v in series if start <= t <= end]
    return sum(values) / len(values) if values else None


def verdicts(report: dict) -> dict:
    """The targets checked: memory growth of each node from a sixth of the run (10 min of 60) to its end,
    and each live rate's mean over the run's first fifth (after its first minute, when the nodes warm
    up) against its last fifth."""
    ran = report["ran_s"]
    mark = ran / 6.0
    memory = {}
    for name, series in report["nodes"].items():
        rss = series["rss_mb"]
        # Judged in the node's latest life: from the mark, or from a minute into a life begun after it.
        born = max(series.get("lives") or [0.0])
        start = mark if born <= mark else born + WARM_UP
        at_mark, at_end = value_at(rss, start), (rss[-1][1] if rss else None)
        growth = None if not at_mark or at_end is None or start > rss[-1][0] else (at_end - at_mark) / at_mark
        memory[name] = {"from_s": round(start, 1), "at_mark_mb": at_mark, "at_end_mb": at_end, "growth": growth,
                        "ok": growth is not None and growth < MAX_MEMORY_GROWTH,
                        "restarts": report["restarts"].get(name, 0)}
    rates = {}
    warm = min(60.0, ran / 10.0)
    fifth = (ran - warm) / 5.0
    for topic, series in report["rates_hz"].items():
        start, end = window_mean(series, warm, warm + fifth), window_mean(series, ran - fifth, ran)
        change = None if not start or end is None else (end - start) / start
        rates[topic] = {"start_hz": start, "end_hz": end, "change": change, "latched": topic in LATCHED_TOPICS,
                        "ok": topic in LATCHED_TOPICS or (change is not None and abs(change) <= MAX_RATE_CHANGE)}
    outcomes = {}
    for m in report["missions"]:
        outcomes[m["outcome"]] = outcomes.get(m["outcome"], 0) + 1
    unexplained = [m for m in report["missions"] if m["outcome"] != "reached" and not m["reason"]]
    return {"mark_s": round(mark, 1), "memory": memory, "rates": rates, "outcomes": outcomes,
            "unexplained_failures": len(unexplained)}


def _fmt(value, spec=".1f", none="-"):
    return none if value is None else format(value, spec)


def soak_markdown(report: dict, checked: dict, chaos: bool) -> str:
    minutes = report["ran_s"] / 60.0
    lines = [f"# Soak: {minutes:.1f} min{' with chaos' if chaos else ''}", "",
             f"Memory (resident MB) at {checked['mark_s'] / 60:.1f} min and at the end, growth between "
             f"(target under {MAX_MEMORY_GROWTH:.0%}); a node restarted after that (chaos) is measured in its "
             f"latest life, from {WARM_UP:.0f} s into it (\"from\").", "",
             "| node | from (min) | MB then | MB at end | growth | restarts | mean CPU (cores) | log (MB) | ok |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, m in checked["memory"].items():
        cpu = [v for _, v in report["nodes"][name]["cpu"]]
        lines.append(f"| {name} | {m['from_s'] / 60:.1f} | {_fmt(m['at_mark_mb'])} | {_fmt(m['at_end_mb'])} | "
                     f"{_fmt(m['growth'], '+.1%')} | "
                     f"{m['restarts']} | {_fmt(sum(cpu) / len(cpu) if cpu else None, '.2f')} | "
                     f"{_fmt(report['log_mb'].get(name), '.3f')} | {'yes' if m['ok'] else 'NO'} |")
    lines += ["", f"Rates (Hz), mean of the run's first and last fifth (target: within {MAX_RATE_CHANGE:.0%}; the "
              "slope and static maps are latched, published once on activation):", "",
              "| topic | start | end | change | ok |", "| --- | --- | --- | --- | --- |"]
    for topic, r in checked["rates"].items():
        lines.append(f"| {topic} | {_fmt(r['start_hz'], '.2f')} | {_fmt(r['end_hz'], '.2f')} | "
                     f"{'latched' if r['latched'] else _fmt(r['change'], '+.1%')} | {'yes' if r['ok'] else 'NO'} |")
    missions = report["missions"]
    lines += ["", f"Missions: {len(missions)} run; " + ", ".join(f"{n} {k}" for k, n in sorted(checked["outcomes"].items()))
              + f"; {checked['unexplained_failures']} failed without a reason.", "",
              "| # | from | to | outcome | time (s) | stalls | protective stops | jerk p95, away from stops (m/s^3) "
              "| contacts (structure, chair into person, person into chair, drop-offs) | reason |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for i, m in enumerate(missions, 1):
        contacts = ", ".join(str(m.get(kind.value, "-")) for kind in Contact)
        lines.append(f"| {i} | {m['from']} | {m['to']} | {m['outcome']} | {m['time_s']} | {m['stalls']} | "
                     f"{m.get('safety_stops', '-')} | {_fmt(m.get('jerk_p95'), '.2f')}, "
                     f"{_fmt(m.get('jerk_p95_away'), '.2f')} | "
                     f"{contacts} | "
                     f"{'' if m['outcome'] == 'reached' else m['reason']} |")
    stops = [m["safety_stops"] for m in missions if m.get("safety_stops") is not None]
    if stops:
        lines += ["", "Protective stops (the monitor zeroing the command by a stopping rule, braked at "
                  f"emergency_decel): {sum(stops)} in {len(stops)} missions, {sum(stops) / len(stops):.1f} a mission."]
    c = report["contacts"]
    lines += ["", "Contacts: " + ", ".join(f"{kind.words} {c[kind.value]}" for kind in Contact) + ".",
              f"Disk: logs {report['disk_mb']['logs']:.1f} MB, recording {report['disk_mb']['recording']:.1f} MB.",
              f"Outages: {report.get('outage_count', len(report['outages']))} (chair held until every node was "
              "active again)."]
    return "\n".join(lines) + "\n"


def soak_picture(path, report: dict) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (mem, rate) = plt.subplots(2, 1, figsize=(12.0, 8.0), sharex=True, layout="constrained")
    for name, series in report["nodes"].items():
        if series["rss_mb"]:
            t, v = zip(*series["rss_mb"])
            mem.plot([x / 60.0 for x in t], v, label=name, lw=1.4)
    mem.set_ylabel("resident memory (MB)")
    mem.set_title("memory per node")
    mem.legend(fontsize=8, ncol=3)
    for topic, series in report["rates_hz"].items():
        if series and topic not in LATCHED_TOPICS:
            t, v = zip(*series)
            rate.plot([x / 60.0 for x in t], v, label=topic, lw=1.2)
    rate.set_ylabel("published rate (Hz, 10 s windows)")
    rate.set_xlabel("time (min)")
    rate.set_title("rates")
    rate.legend(fontsize=8, ncol=2)
    path = Path(path)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path


def write_soak(out, report: dict, chaos: bool) -> dict:
    """soak.json, soak.md and soak.png under ``out``; returns the verdicts."""
    out = Path(out)
    checked = verdicts(report)
    (out / "soak.json").write_text(json.dumps(report, indent=1))
    (out / "soak.md").write_text(soak_markdown(report, checked, chaos))
    soak_picture(out / "soak.png", report)
    return checked
