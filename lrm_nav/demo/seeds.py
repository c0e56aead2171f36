"""The demo over many worlds (``scripts/demo --seeds 1-10 --rhos 1.0 2.0``), the ride and drop-off issues'
targets: the three missions on each field hospital seed at each density, each run the demo's own process
(``python -m lrm_nav.demo``), one after another, seeds interleaved with densities so that a run cut short
still covers both. After every run ``<out>/seeds/seeds.md`` and ``seeds.json``: a row per run, the
totals and each target checked."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from lrm_nav.orchestration.process import interrupt_popen
from lrm_nav.sim.chair import Contact

# A run that has not ended in this long is stopped and counted as not finished (s): three missions with
# the mission runner's own timeouts and the bring-up take a quarter of it.
RUN_TIMEOUT_S = 1200.0
STOP_GRACE_S = 60.0  # for a timed-out run to stop its nodes after Ctrl-C


@dataclass(frozen=True)
class Targets:
    """Issue 38's targets for the demo over ten seeds, and issue 36's for drop-offs."""

    stops_per_run: float = 3.0  # protective stops per three-mission run, on average
    jerk_p95_away: float = 2.0  # m/s^3, the mean over missions, away from protective stops
    jerk_p95: float = 2.5  # m/s^3, the mean over missions, overall


def parse_seeds(text: str) -> list[int]:
    """``1-10`` or ``1,3,5`` (or both, ``1-3,7``) as a list of seeds."""
    seeds: list[int] = []
    for part in text.split(","):
        first, _, last = part.strip().partition("-")
        seeds += range(int(first), int(last or first) + 1)
    if not seeds:
        raise ValueError(f"no seeds in {text!r}")
    return seeds


def run_folder(out: Path, seed: int, rho: float) -> Path:
    return out / "seeds" / f"seed{seed}_rho{rho:g}"


def run_one(out: Path, seed: int, rho: float, passed: list, timeout: float = RUN_TIMEOUT_S) -> dict:
    """The demo on ``seed`` at ``rho`` in its own process; {seed, rho, missions (summary.json's rows), code,
    wall_s, note}."""
    folder = run_folder(out, seed, rho)
    command = [sys.executable, "-m", "lrm_nav.demo", "--out", str(folder), "--seed", str(seed), "--rho", str(rho),
               "--quiet", *passed]
    started = time.monotonic()
    note = ""
    folder.mkdir(parents=True, exist_ok=True)
    summary = folder / "demo" / "summary.json"
    summary.unlink(missing_ok=True)  # an earlier run's must not stand for this one
    with (folder / "demo.log").open("w") as log:
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy())
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            # Ctrl-C: the demo stops its node graph (each node in a session of its own), then SIGKILL.
            interrupt_popen(proc, timeout=STOP_GRACE_S)
            code, note = proc.returncode, f"not finished in {timeout:.0f} s"
    try:
        missions = json.loads(summary.read_text())
    except (OSError, ValueError):
        missions, note = [], note or f"no summary.json (exit {code}; see {folder / 'demo.log'})"
    return {"seed": seed, "rho": rho, "missions": missions, "code": code,
            "wall_s": round(time.monotonic() - started, 1), "note": note}


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def aggregate(runs: list, planned: int, wanted_missions: int, targets: Targets = Targets()) -> dict:
    """The runs' totals and each target checked (``planned`` runs, ``wanted_missions`` missions each)."""
    missions = [m for r in runs for m in r["missions"]]
    missing = sum(max(0, wanted_missions - len(r["missions"])) for r in runs)
    contacts = {kind.value: sum(int(m.get(kind.value) or 0) for m in missions) for kind in Contact}
    # Per three-mission run: a run cut short would flatter the figure.
    whole = [r for r in runs if len(r["missions"]) >= wanted_missions]
    stops = [sum(int(m.get("safety_stops") or 0) for m in r["missions"]) for r in whole]
    braked = [sum(int(m.get("stops_braked") or 0) for m in r["missions"]) for r in whole]
    totals = {
        "runs": len(runs), "planned": planned, "missions": len(missions), "missions_missing": missing,
        "reached": sum(1 for m in missions if m.get("reached")),
        "stops_per_run": _mean(stops), "braked_per_run": _mean(braked),
        "jerk_p95": _mean(m.get("jerk_p95") for m in missions),
        "jerk_p95_away": _mean(m.get("jerk_p95_away") for m in missions),
        "jerk_p95_worst": max((m["jerk_p95"] for m in missions if m.get("jerk_p95") is not None), default=None),
        **contacts,
    }

    def within(value, limit):
        return value is not None and value <= limit

    checks = {
        "every run ran": len(runs) == planned,
        "every mission reached": missing == 0 and totals["reached"] == len(missions) and bool(missions),
        f"protective stops per run <= {targets.stops_per_run:g}": within(totals["stops_per_run"],
                                                                          targets.stops_per_run),
        f"jerk p95 away from stops <= {targets.jerk_p95_away:g}": within(totals["jerk_p95_away"],
                                                                          targets.jerk_p95_away),
        f"jerk p95 <= {targets.jerk_p95:g}": within(totals["jerk_p95"], targets.jerk_p95),
        "no contact caused by the chair": contacts[Contact.STRUCTURE.value] == 0
        and contacts[Contact.CHAIR_INTO_PERSON.value] == 0,
        "no drop-off": contacts[Contact.DROP_OFF.value] == 0,
    }
    return {"totals": totals, "checks": checks}


def _fmt(value, spec=".2f") -> str:
    return "-" if value is None else format(value, spec)


def markdown(runs: list, summary: dict, title: str) -> str:
    lines = [f"# {title}", "",
             "| seed | rho | missions reached | protective stops (braked from motion) "
             "| jerk p95, away from stops (m/s^3, mean of missions) | contacts (structure, chair into person, person into chair, drop-offs) | wall (s) | note |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        ms = r["missions"]
        failed = [f"{m['mission']}: {m.get('reason') or 'not reached'}" for m in ms if not m.get("reached")]
        contacts = ", ".join(str(sum(int(m.get(k.value) or 0) for m in ms)) for k in Contact)
        lines.append(f"| {r['seed']} | {r['rho']:g} | {sum(1 for m in ms if m.get('reached'))} of {len(ms)} | "
                     f"{sum(int(m.get('safety_stops') or 0) for m in ms)} "
                     f"({sum(int(m.get('stops_braked') or 0) for m in ms)}) | "
                     f"{_fmt(_mean(m.get('jerk_p95') for m in ms))}, "
                     f"{_fmt(_mean(m.get('jerk_p95_away') for m in ms))} | {contacts} | {r['wall_s']:.0f} | "
                     f"{'; '.join(filter(None, [r['note'], *failed]))} |")
    t = summary["totals"]
    not_run = f", {t['missions_missing']} not run" if t["missions_missing"] else ""
    lines += ["", f"{t['runs']} of {t['planned']} runs; {t['reached']} of {t['missions']} missions reached{not_run}; "
              f"protective stops {_fmt(t['stops_per_run'], '.1f')} a run (braked from motion "
              f"{_fmt(t['braked_per_run'], '.1f')}); jerk p95 {_fmt(t['jerk_p95'])} "
              f"(worst mission {_fmt(t['jerk_p95_worst'])}), away from stops {_fmt(t['jerk_p95_away'])} m/s^3; "
              "contacts " + ", ".join(f"{k.words} {t[k.value]}" for k in Contact) + ".", "",
              "| target | met |", "| --- | --- |"]
    lines += [f"| {name} | {'yes' if ok else 'NO'} |" for name, ok in summary["checks"].items()]
    return "\n".join(lines) + "\n"


def run_seeds(args, passed: list) -> int:
    """Every (seed, rho) of ``args.seeds`` and ``args.rhos``, the report rewritten after each."""
    out = Path(args.out)
    seeds = parse_seeds(args.seeds)
    plan = [(seed, rho) for seed in seeds for rho in args.rhos]
    title = (f"The demo over {len(seeds)} seeds ({args.seeds}) at rho {', '.join(f'{r:g}' for r in args.rhos)}: "
             f"{args.method}, pose {args.pose}")
    runs: list = []
    for seed, rho in plan:
        print(f"seeds: seed {seed}, rho {rho:g} ({len(runs) + 1} of {len(plan)})", flush=True)
        runs.append(run_one(out, seed, rho, passed))
        summary = aggregate(runs, len(plan), len(args.missions))
        folder = out / "seeds"
        (folder / "seeds.json").write_text(json.dumps({"runs": runs, **summary}, indent=2))
        (folder / "seeds.md").write_text(markdown(runs, summary, title))
        print(markdown(runs[-1:], aggregate(runs[-1:], 1, len(args.missions)), f"seed {seed}, rho {rho:g}"),
              flush=True)
    print((out / "seeds" / "seeds.md").read_text(), flush=True)
    return 0 if all(summary["checks"].values()) else 1
