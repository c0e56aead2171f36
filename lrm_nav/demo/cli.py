"""The main job: the paper's three missions in the simulated field hospital, through the real node graph.

Generates the trial's world (a DEM, the static map, the fake base's scenario), writes a bringup file for
field_sim, the four layers, risk_fusion and mppi_controller, runs intake, intra-facility transfer and
egress one after another over DDS, and writes under ``<out>/demo/``: a PNG per mission (the four layers,
the fused map and the driven path) and the summary table (``summary.md``, ``summary.json``).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import yaml

from lrm_nav.core.grid import GridGeometry
from lrm_nav.executables import DEMO_GRAPH, params_file
from lrm_nav.sim.chair import Contact
from lrm_nav.io.config import load_stack
from lrm_nav.sim.world import generate_world
from lrm_nav.sim.world_files import (POSE_MODES, WorldFiles, load_layout, method_overrides, pose_overrides, site_extent,
                                    site_overrides, write_world)


def bringup_spec(world, files: WorldFiles, method: str, missions, resolution: float, camera_size=None,
                 pose: str = "localized") -> dict:
    """The demo's bringup: field_sim, the localiser, the four layers, risk_fusion and mppi_controller on
    ``world`` and its ``files``, fusing by ``method``, the pose as ``pose`` gives it (POSE_MODES);
    ``camera_size`` (w, h) in place of field_sim.yaml's."""
    params = site_overrides(world, files, resolution)
    for node, values in (*method_overrides(method).items(), *pose_overrides(pose).items()):
        params.setdefault(node, {}).update(values)
    if camera_size:
        params["field_sim"].update(camera_width=camera_size[0], camera_height=camera_size[1])
    # The localiser starts where the chair does, as a nurse sets the chair's pose on the map once.
    start = params["field_sim"].get("start", "triage")
    params["localizer"]["initial_pose"] = [*map(float, world.place(start)), 0.0]
    places = {name: list(world.place(name)) for name in
              ("triage", "discharge", "staging", *[t.name for t in world.tents], *[f"{t.name}_door" for t in world.tents])}
    return {
        "world_frame": "map",
        "nodes": [{"executable": node, "params_file": params_file(node), "params": params.get(node, {})}
                  for node in DEMO_GRAPH],
        "missions_file": "missions.yaml",
        "missions": list(missions),
        "places": places,
    }


SOAK_START = "triage"
RECORD_LIMIT_MB = 1000.0  # the demo's bag: about 7 minutes of the demo (issue 26's bounded disk)


def prepare(args, folder: str):
    """The world of ``args`` written under <out>/<folder>, its bringup file; (out, world, spec_path, site)."""
    out = Path(args.out) / folder
    out.mkdir(parents=True, exist_ok=True)
    world = generate_world(args.seed, args.rho, load_layout())
    files = write_world(world, out / "world")
    resolution = load_stack().fusion.fusion.window.resolution
    missions = [] if args.soak is not None else args.missions
    spec = bringup_spec(world, files, args.method, missions, resolution=resolution, pose=args.pose)
    if args.soak is not None:  # where the soak's first mission begins, for the chair and its localiser
        nodes = {node["executable"]: node for node in spec["nodes"]}
        nodes["field_sim"]["params"]["start"] = SOAK_START
        nodes["localizer"]["params"]["initial_pose"] = [*map(float, world.place(SOAK_START)), 0.0]
    spec_path = out / "bringup.yaml"
    spec_path.write_text(yaml.safe_dump(spec, sort_keys=False))
    site = GridGeometry.covering(*site_extent(world, resolution), resolution)
    return out, world, spec_path, site


def soak(args) -> int:
    """``--soak MINUTES``: missions without end, sampled, then soak.json/.md/.png (lrm_nav.demo.soak)."""
    from lrm_nav.orchestration.bringup import run
    from lrm_nav.demo.recorder import MissionRecorder
    from lrm_nav.demo.soak import SoakPlan, SoakSampler, soak_report, write_soak

    out, world, spec_path, site = prepare(args, "soak")
    recording = out / "recording"
    shutil.rmtree(recording, ignore_errors=True)
    recording.mkdir()
    cameras = recorded_cameras()
    held = {}

    def recorder(node):
        held["recorder"] = MissionRecorder(node, site, world.wall_boxes(), recording / "soak", cameras,
                                           bag_limit_mb=args.record_limit_mb, rotate=True, pictures=False,
                                           camera_recording=args.record_cameras)
        held["plan"].recorder = held["recorder"]
        return held["recorder"]

    def sampler(node, manager):
        held["sampler"] = SoakSampler(node, manager, held["plan"])
        return held["sampler"]

    held["plan"] = plan = SoakPlan(world, args.soak, args.seed, SOAK_START)
    print(f"soak: {args.soak:g} min, field hospital seed {args.seed}, rho {args.rho}, {args.method}"
          f"{', chaos' if args.chaos else ''}", flush=True)
    outages: list = []
    code, _ = run(spec_path, log_dir=out / "logs", quiet=args.quiet, recorder_factory=recorder, chaos=args.chaos,
                  chaos_seed=args.seed, outages=outages, plan=plan, watcher_factory=sampler, chaos_period=(30.0, 90.0))
    rec = held.get("recorder")
    if rec is not None:
        rec.close()
    sampler_ = held.get("sampler")
    restarts = dict(sampler_.manager.restart_count) if sampler_ else {}
    report = soak_report(plan, sampler_, rec.contacts_by if rec else (0,) * len(Contact), out / "logs", recording, restarts,
                         outages, sampler_.manager.outage_count if sampler_ else None)
    checked = write_soak(out, report, args.chaos)
    print((out / "soak.md").read_text())
    print(f"soak: {len(plan.missions)} mission(s) in {report['ran_s'] / 60:.1f} min; wrote {out / 'soak.md'}, "
          f"{out / 'soak.json'}, {out / 'soak.png'}", flush=True)
    bad = [n for n, m in checked["memory"].items() if not m["ok"]] + \
          [t for t, r in checked["rates"].items() if not r["ok"]]
    if bad:
        print(f"soak: off target: {', '.join(bad)}", flush=True)
    return code


def console(args) -> int:
    """``--console``: the simulated stack with the dispatch console and no missions of its own (they come
    from the page or its API), until Ctrl-C. The console runs as its own process, a DDS client of the graph
    like any other; its history is <out>/console/console.sqlite, kept from one run to the next."""
    import os
    import secrets
    import subprocess
    import sys

    from lrm_nav.console.main import TOKEN_ENV
    from lrm_nav.orchestration.bringup import run
    from lrm_nav.orchestration.process import interrupt_popen

    args.missions = []
    out, world, spec_path, site = prepare(args, "console")
    token = os.environ.get(TOKEN_ENV) or secrets.token_urlsafe(16)
    command = [sys.executable, "-m", "lrm_nav.console.main", "--db", str(out / "console.sqlite"),
               "--host", args.console_host, "--port", str(args.console_port)]
    proc = subprocess.Popen(command, env={**os.environ, TOKEN_ENV: token})
    print(f"console: http://{args.console_host}:{args.console_port}/ (staff token: {token}); field hospital seed "
          f"{args.seed}, rho {args.rho}, {args.method}; Ctrl-C ends it", flush=True)
    try:
        code, _ = run(spec_path, log_dir=out / "logs", quiet=args.quiet)
    finally:
        interrupt_popen(proc, timeout=15.0)
    return code


def write_summary(out: Path, rows: list, outages: list, args) -> str:
    """summary.md: a row per mission (reached, time, path, clearance, risk, contacts by kind, stalls, safety
    stops, ride comfort), each recovery step, and the outages; returns its table."""
    header = ("| mission | reached | time (s) | path (m) | min clearance (m) | peak fused risk | collisions "
              "| of them: structure, chair into person, person into chair, drop-offs | stalls "
              "| protective stops (of them braked from motion) "
              "| accel peak, p95 (m/s^2) | jerk peak, p95, p95 away from stops (m/s^3) "
              "| pose ATE RMSE, worst, RPE (m) |")
    lines = [header, "|" + " --- |" * 13]
    for r in rows:
        lines.append(f"| {r['mission']} | {'yes' if r['reached'] else 'no: ' + r['reason']} | {r['time_s']} | "
                     f"{r['path_m']} | {r['min_clearance_m']} | {r['peak_fused_risk']} | {r['collisions']} | "
                     f"{', '.join(str(r[kind.value]) for kind in Contact)} | "
                     f"{r['stalls']} | {r['safety_stops']} ({_or_dash(r.get('stops_braked'))}) | "
                     f"{r['accel_peak']}, {r['accel_p95']} | "
                     f"{r['jerk_peak']}, {r['jerk_p95']}, {_or_dash(r.get('jerk_p95_away'))} | "
                     f"{r['pose_ate_m']}, {r['pose_max_m']}, {r['pose_rpe_m']} |")
    steps = [f"- {r['mission']}: {step}" for r in rows for step in r["recoveries"]]
    if steps:
        lines += ["", "Recovery steps (the controller's status while stalled):", "", *steps]
    if outages:
        lines += ["", "Outages (a node lost; the chair held until every node was active again):", "",
                  "| node | why | chair held (s) |", "| --- | --- | --- |"]
        lines += [f"| {o.node} | {o.why} | {'not restored' if o.held is None else f'{o.held:.1f}'} |" for o in outages]
    table = "\n".join(lines)
    (out / "summary.md").write_text(f"# Demo: seed {args.seed}, rho {args.rho}, {args.method}, pose {args.pose}"
                                    f"{' (chaos)' if args.chaos else ''}\n\n{table}\n")
    return table


def _or_dash(value) -> str:
    return "-" if value is None else str(value)


def recorded_cameras() -> tuple:
    """The cameras the bag holds: every camera field_sim renders (the side ones too, which the safety
    monitor and dynamic_layer read), so the bag replays into every camera consumer."""
    from lrm_nav.io.config import load_settings, node_files
    from lrm_nav.sim.field import FieldSimSettings

    return load_settings(FieldSimSettings, "field_sim", node_files("field_sim")).rig.cameras


def main(argv=None) -> int:
    from lrm_nav.orchestration.bringup import run
    from lrm_nav.demo.recorder import CAMERA_EVERY, CAMERA_RECORDINGS, MissionRecorder

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="output folder (default: out); results go in <out>/demo")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rho", type=float, default=1.0)
    parser.add_argument("--method", default="noisy_or")
    parser.add_argument("--missions", nargs="+", default=["intake", "transfer", "egress"])
    parser.add_argument("--pose", choices=list(POSE_MODES), default="localized",
                        help="the chair's pose: localized (drifting odometry held by the localiser, default), drift "
                             "(drifting odometry alone: the paper's field failure), ideal (the truth)")
    parser.add_argument("--quiet", action="store_true", help="do not stream the nodes' logs")
    parser.add_argument("--chaos", action="store_true",
                        help="kill and restart a random layer node every 8-15 s during the missions "
                             "(every 30-90 s in a soak run)")
    parser.add_argument("--soak", type=float, metavar="MINUTES",
                        help="the soak run: missions between the site's named places for MINUTES, then a report "
                             "in <out>/soak (soak.json, soak.md, soak.png); --missions is ignored")
    parser.add_argument("--record-limit-mb", type=float, default=RECORD_LIMIT_MB,
                        help=f"the recording's size limit (default {RECORD_LIMIT_MB:.0f} MB): the demo stops "
                             "recording there, a soak run keeps its newest half-limit splits")
    parser.add_argument("--record-cameras", choices=CAMERA_RECORDINGS, default="compressed",
                        help="compressed (default): every camera frame as image_transport's compressed and "
                             "compressedDepth, a field bag bag_replay plays into the layers; reduced: raw frames, "
                             f"one in {CAMERA_EVERY}")
    parser.add_argument("--console", action="store_true",
                        help="the dispatch console over the simulated stack, no missions of its own (they come "
                             "from the page, http://127.0.0.1:8080/ by default), until Ctrl-C")
    parser.add_argument("--console-host", default="127.0.0.1",
                        help="the console's address (default 127.0.0.1; on another the token the demo prints, or "
                             "LRM_CONSOLE_TOKEN, guards it)")
    parser.add_argument("--console-port", type=int, default=8080)
    parser.add_argument("--seeds", metavar="SEEDS",
                        help="the demo on every field hospital seed of SEEDS (1-10, or 1,3,5) at every --rhos, "
                             "each run its own process, one after another; the table and the targets in "
                             "<out>/seeds/seeds.md")
    parser.add_argument("--rhos", type=float, nargs="+", default=[1.0, 2.0], help="the densities of --seeds")
    args = parser.parse_args(argv)
    if args.seeds:
        from lrm_nav.demo.seeds import run_seeds

        passed = ["--method", args.method, "--pose", args.pose, "--missions", *args.missions,
                  "--record-limit-mb", str(args.record_limit_mb), "--record-cameras", args.record_cameras]
        return run_seeds(args, passed + (["--chaos"] if args.chaos else []))
    if args.console:
        return console(args)
    if args.soak is not None:
        return soak(args)
    out, world, spec_path, site = prepare(args, "demo")
    # The bag is written in a folder of its own (rosbag2 will not write into an existing one), then its
    # demo.mcap and metadata.yaml move up: out/demo/demo.mcap, and out/demo is a bag folder too.
    recording = out / ".recording"
    shutil.rmtree(recording, ignore_errors=True)
    recording.mkdir()
    print(f"demo: field hospital seed {args.seed}, rho {args.rho}, {args.method}, pose {args.pose}; missions "
          f"{args.missions}", flush=True)
    recorders = []

    cameras = recorded_cameras()

    def recorder(node):
        recorders.append(MissionRecorder(node, site, world.wall_boxes(), recording / "demo", cameras,
                                         bag_limit_mb=args.record_limit_mb, camera_recording=args.record_cameras))
        return recorders[-1]

    start = time.monotonic()
    outages: list = []
    code, results = run(spec_path, log_dir=out / "logs", quiet=args.quiet, recorder_factory=recorder,
                        chaos=args.chaos, chaos_seed=args.seed, outages=outages)
    for rec in recorders:
        rec.close()
    for name in ("demo.mcap", "metadata.yaml"):
        if (recording / "demo" / name).exists():
            (recording / "demo" / name).replace(out / name)
    shutil.rmtree(recording, ignore_errors=True)
    rows = recorders[0].rows if recorders else []
    images = recorders[0].write(out) if recorders else []
    table = write_summary(out, rows, outages, args)
    (out / "summary.json").write_text(json.dumps(rows, indent=2))
    print(table)
    print(f"demo: {len(results)} mission(s) in {time.monotonic() - start:.0f} s; wrote {', '.join(images)}, "
          f"{out / 'demo.mcap'} and "
          f"{out / 'summary.md'}", flush=True)
    return code


if __name__ == "__main__":
    raise SystemExit(main())
