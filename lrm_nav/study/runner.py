"""One run of the paired Monte-Carlo study: a trial driven with one fusion method, without DDS.

The run builds the stack's ``Pipeline`` from the nodes' own params files (``io.config.load_stack``), changing
only what the study varies (``config/montecarlo.yaml``'s overrides, the trial's world and the method), and
steps simulated time: the trial's world writes its DEM and prior map, which the slope and static layers
read with the nodes' code; the field simulation's cameras feed the terrain and dynamic layers as the
Orbbec driver would; fusion, the route and MPPI decide; the safety monitor checks each command on the
same depth frames and the chair's lean; the pymunk chair drives behind the command gate.
Run i at density rho uses the same world, people and mission for every method.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import tempfile
from dataclasses import asdict, dataclass, field

import numpy as np
import yaml

from lrm_nav.core.camera import depth_from_millimetres
from lrm_nav.core.geometry import roll_pitch_from_quaternion
from lrm_nav.core.safety import ProtectiveStops, SafetyState
from lrm_nav.core.grid import LETHAL, GridGeometry
from lrm_nav.core.layers.static import static_layer
from lrm_nav.core.mppi.controller import State
from lrm_nav.core.mppi.route import RouteSettings, plan_route
from lrm_nav.core.pipeline import LocalizationStage, Pipeline, StackSettings
from lrm_nav.core.q500m import Footprint, ride_comfort
from lrm_nav.core.settings import from_flat, nested, setting
from lrm_nav.core.stack import RiskFusionSettings
from lrm_nav.io.config import load_cost_table, load_settings, load_stack, node_files
from lrm_nav.io.dem import slope_layer_map
from lrm_nav.io.paths import config_path
from lrm_nav.io.ply import read_ply_points
from lrm_nav.sim.field import FieldSimSettings, FieldSimulation
from lrm_nav.sim.trajectory_error import trajectory_errors
from lrm_nav.sim.truth import true_risk
from lrm_nav.sim.world import World, generate_world
from lrm_nav.study.trials import RunOutcome, Trial
from lrm_nav.sim.world_files import load_layout, method_overrides, site_overrides, write_world

METHODS = ("noisy_or", "max", "log_odds", "none")


@dataclass(frozen=True)
class RunRules:
    """How a run ends, and what counts as high risk."""

    speed_for_timeout: float = setting(0.25, "a run times out after its shortest path at this speed ...", "m/s")
    timeout_margin: float = setting(30.0, "... plus this", "s")
    stuck_seconds: float = setting(90.0, "no stuck_distance of progress in this long: stuck (a backstop: the "
                                         "controller stalls, recovers and aborts by itself well before)", "s")
    stuck_distance: float = setting(0.3, "progress that resets the stuck clock", "m")
    high_risk: float = setting(0.3, "ground-truth risk above this is a high-risk zone (the paper's threshold)",
                               "0..1")


@dataclass(frozen=True)
class StudySettings:
    """``config/montecarlo.yaml``: the study's trials, its run rules, and the node parameters it changes."""

    runs: int = setting(50, "runs per density")
    densities: tuple[float, ...] = setting((1.0, 1.5, 2.0), "hazard densities rho")
    methods: tuple[str, ...] = setting(METHODS, "fusion methods compared")
    poses: tuple[str, ...] = setting(("localized",), "where the stack's pose comes from (--pose): ideal, drift, "
                                                     "localized; each a Table I, paired")
    seed: int = setting(0, "seed of the trials")
    rules: RunRules = nested(RunRules)
    # ((node, ((parameter, value), ...)), ...): what the study runs in place of the shipped params files,
    # frozen so that a study (and the trials it caches) hashes by value.
    overrides: tuple = field(default=(), metadata={"mounts": True})

    def override_map(self) -> dict:
        return {node: dict(values) for node, values in self.overrides}

    def validate(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or self.runs < 1 or not self.densities:
            raise ValueError(f"a study needs runs >= 1, densities and methods among {METHODS}")


def load_study(path=None) -> StudySettings:
    """The study's settings from ``path`` (default: the package's config/montecarlo.yaml)."""
    data = yaml.safe_load(open(path or config_path("montecarlo.yaml")).read()) or {}
    settings = from_flat(StudySettings, data.get("study") or {})
    return dataclasses.replace(settings, overrides=freeze_overrides(data.get("overrides") or {}))


def freeze_overrides(overrides: dict) -> tuple:
    """{node: {name: value}} as nested tuples (lists as tuples), hashable and ordered."""
    def frozen(v):
        return tuple(frozen(x) for x in v) if isinstance(v, (list, tuple)) else v
    return tuple((node, tuple(sorted((k, frozen(v)) for k, v in values.items())))
                 for node, values in sorted(overrides.items()))


def _merge(*overrides: dict) -> dict:
    out: dict = {}
    for part in overrides:
        for node, values in part.items():
            out.setdefault(node, {}).update(values)
    return out


@dataclass
class TrialSetting:
    """What every method's run of a trial shares: the world, what its layers read from its files, the
    ground truth and the shortest path. Arrays are read-only: no run may change what the next starts from."""

    world: World
    stack: StackSettings  # with the trial's site; the method is set per run
    field: FieldSimSettings
    slope: tuple  # (risk, geometry) as slope_layer publishes it
    static: tuple  # (risk, geometry) as static_layer publishes it
    truth: np.ndarray  # ground-truth risk 0..100 on the slope map's grid
    optimal: float  # l of SPL (m)
    prior_map: np.ndarray  # (n, 3) the prior map's points, as the static layer and the localiser read them
    site: dict = field(default_factory=dict)  # the trial's parameter overrides


def trial_overrides(study: StudySettings, world: World, files) -> dict:
    """The study's overrides, then the trial's site (its files, its extent on the windows' lattice)."""
    # The fused map's lattice as this study sets it (a swept resolution moves the site's lattice with it).
    overrides = study.override_map()
    resolution = load_settings(RiskFusionSettings, "risk_fusion",
                               overrides=overrides.get("risk_fusion")).fusion.window.resolution
    return _merge(overrides, site_overrides(world, files, resolution))


@functools.lru_cache(maxsize=2)
def trial_setting(trial: Trial, study: StudySettings) -> TrialSetting:
    """Build a trial's world once per trial and process (a worker runs all methods of a trial together):
    its files are written to a scratch folder and read back by the slope and static layers' own code."""
    return world_setting(generate_world(trial.world_seed, trial.rho, load_layout()), trial, study)


def world_setting(world: World, trial: Trial, study: StudySettings) -> TrialSetting:
    """What every method's run of ``trial`` in ``world`` shares (a scene built by hand: a test's walkers)."""
    with tempfile.TemporaryDirectory(prefix="lrm_trial_") as scratch:
        files = write_world(world, scratch)
        site = trial_overrides(study, world, files)
        stack = load_stack(overrides=site)
        slope = slope_layer_map(stack.slope)
        static_geometry = GridGeometry.covering(*stack.static.area.extent, stack.static.window.resolution)
        prior_map = read_ply_points(stack.static.map_file)  # what static_layer and the localiser read
        static = static_layer(prior_map, static_geometry, stack.static.band)
    field_settings = load_settings(FieldSimSettings, "field_sim", node_files("field_sim"), site.get("field_sim"))
    truth = true_risk(world, slope.geometry, load_cost_table(stack.terrain.cost_table or None), stack.slope.tiers)
    for layer in (slope.risk, static, truth, prior_map):
        layer.setflags(write=False)
    optimal = shortest_path_length(static, static_geometry, trial.start, trial.goal)
    return TrialSetting(world, stack, field_settings, (slope.risk, slope.geometry), (static, static_geometry), truth,
                        optimal, prior_map, site)


@functools.lru_cache(maxsize=1)
def _truth_inputs():
    """(cost table, slope tiers, resolution, the safety monitor's max_tilt_deg) of the shipped stack, for
    the trials' answers."""
    stack = load_stack()
    return (load_cost_table(stack.terrain.cost_table or None), stack.slope.tiers,
            stack.fusion.fusion.window.resolution, stack.safety.safety.tilt.max_tilt_deg)


def trial_answer(world: World, start, goal):
    """The ground truth's answer for a mission in ``world`` (``sim.truth.RouteAnswer``): the site's true
    risk (slopes, surfaces, tent walls, keep-outs) on the windows' lattice, the real chair's half-width,
    ground steeper than the chair may lean (the safety monitor's ``max_tilt_deg``, the Q500M's rated 8
    degrees) impassable: a way over it is no way for this chair, and the monitor rightly stops it there."""
    from lrm_nav.sim.truth import route_answer, true_slope
    from lrm_nav.sim.world_files import site_extent

    table, tiers, resolution, max_tilt = _truth_inputs()
    geometry = GridGeometry.covering(*site_extent(world, resolution), resolution)
    truth = true_risk(world, geometry, table, tiers)
    return route_answer(truth, geometry, start, goal, Footprint.q500m().width / 2.0,
                        impassable=true_slope(world, geometry) > max_tilt)


def shortest_path_length(static: np.ndarray, geometry: GridGeometry, start, goal) -> float:
    """l of SPL: the shortest collision-free path in the layout (walls and keep-outs, inflated by the real
    chair's half-width), ignoring risk."""
    mu = np.where(static >= LETHAL, 1.0, 0.0).astype(np.float32)
    shortest = RouteSettings(risk_weight=0.0, clearance_weight=0.0)
    route = plan_route(mu, geometry, start[:2], goal, Footprint.q500m().width / 2.0, shortest, lethal=1.0)
    if route is None:
        return math.hypot(goal[0] - start[0], goal[1] - start[1])
    pts = np.vstack([start[:2], route, goal])
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


def run_stack(setting: TrialSetting, method: str) -> StackSettings:
    """The stack of a trial's run with ``method``: the shipped config, the study's and the trial's
    overrides, and the method; the command gate is that of the chair the study drives (field_sim's, as
    in the demo), not q500m_base's."""
    stack = load_stack(overrides=_merge(setting.site, method_overrides(method)))
    return dataclasses.replace(stack, drive=setting.field.driver.drive)


def run_trial(trial: Trial, method: str, study: StudySettings | None = None, keep_path: bool = False,
              max_time: float = 0.0, setting: TrialSetting | None = None) -> dict:
    """Drive one trial with ``method``; returns its record (metrics, and the path if asked). ``setting``: a
    world built by hand (``world_setting``) in place of the trial's own."""
    study = study or load_study()
    setting = setting or trial_setting(trial, study)
    rules = study.rules
    stack = run_stack(setting, method)
    pipeline = Pipeline(stack, load_cost_table(stack.terrain.cost_table or None))
    pipeline.set_precomputed("slope", *setting.slope, 0.0)
    pipeline.set_precomputed("static", *setting.static, 0.0)
    pipeline.controller.set_goal(*trial.goal)
    sim = FieldSimulation(setting.world, setting.field, trial.start)

    localization = LocalizationStage(stack.localizer)
    if stack.localizer.localizer.registration:
        localization.set_map(setting.prior_map)
    localization.localizer.set_initial(trial.start, sim.odometry.pose)
    truth_path, estimate_path = [], []  # (t, x, y, yaw) of the truth and of the stack's pose, each cycle

    timeout = setting.optimal / rules.speed_for_timeout + rules.timeout_margin
    if max_time:
        timeout = min(timeout, max_time)
    dt = 1.0 / stack.controller.rate
    physics_steps = max(1, int(round(setting.field.driver.odom_rate * dt)))
    physics_dt = dt / physics_steps
    camera_period = 1.0 / setting.field.cameras.camera_rate
    t, next_frame = 0.0, 0.0
    path = [trial.start[:2]]
    least_clearance = math.inf
    progress_at, progress_pos = 0.0, np.array(trial.start[:2])
    speeds = [sim.chair.velocity[0]]  # forward speed at each control step, for ride comfort
    interventions = 0  # control cycles whose command the safety monitor changed
    stops = ProtectiveStops()  # the monitor's protective stops begun (INTERFACES.md)
    outcome = RunOutcome.TIMEOUT
    reason = f"not reached in {timeout:.0f} s"
    while t < timeout:
        # The stack knows only its odometry and its localiser's pose; the truth is the camera's and the metrics'.
        odom_pose, odom3 = sim.odometry.pose, sim.odom_pose()
        located = localization.pose3(odom3)
        x, y, yaw = located.xy_yaw
        truth_path.append((t, *sim.chair.pose))
        estimate_path.append((t, x, y, yaw))
        if t >= next_frame:
            for shot in sim.shoot(t, sim.base_pose(), colour=False):
                depth = depth_from_millimetres(shot.depth_mm)
                pipeline.add_frame(shot.camera, depth, shot.labels, sim.intrinsics, located, t, odom_pose)
                if shot.camera in localization.cameras:
                    localization.add_frame(shot.camera, depth, sim.intrinsics, odom_pose)
            localization.register(t, odom_pose)
            next_frame += camera_period
            pipeline.publish_layers(x, y, t)
        decision = pipeline.control((x, y, yaw), sim.odometry.velocity, t, roll_pitch_from_quaternion(*sim.base()[1]),
                                    odom_pose, localization.localizer.variance)
        verdict = pipeline.verdict
        if verdict.state is not SafetyState.CLEAR and (verdict.v, verdict.w) != tuple(decision.command):
            interventions += 1
        stops.update(t, verdict.protective, sim.chair.velocity[:2])
        if decision.state is State.REACHED:
            # Reached when the truth says so, not when the chair believes it.
            missed = math.hypot(sim.chair.pose[0] - trial.goal[0], sim.chair.pose[1] - trial.goal[1])
            if missed <= stack.controller.controller.goal_tolerance:
                outcome, reason = RunOutcome.SUCCESS, decision.reason
            else:
                outcome, reason = RunOutcome.MISSED, (f"{decision.reason} by the stack's pose, but the chair is "
                                                      f"{missed:.2f} m from the goal")
            break
        if decision.state is State.ABORTED:  # the controller's recoveries did not help: it gave up, and said why
            outcome, reason = RunOutcome.ABORTED, decision.reason
            break
        # The people walk at the control rate; their bodies glide to the new places over the physics steps.
        sim.move_people(dt)
        for _ in range(physics_steps):
            sim.drive(*pipeline.wheels(t, physics_dt), physics_dt)
            t += physics_dt
            # Every odometry message, as the localiser and the monitor nodes take /odom (the monitor's jump
            # rule looks at each step).
            localization.on_odometry(t, sim.odometry.pose)
            pipeline.safety.set_odometry(t, sim.odometry.pose, velocity=sim.odometry.velocity)
        x, y, yaw = sim.chair.pose
        path.append((x, y))
        speeds.append(sim.chair.velocity[0])
        if sim.chair.drop_offs:  # a wheel over an edge: the patient pitched, the run failed
            outcome, reason = RunOutcome.DROP_OFF, "a wheel went over a drop-off's edge"
            break
        least_clearance = min(least_clearance, sim.clearance())
        if math.hypot(x - progress_pos[0], y - progress_pos[1]) > rules.stuck_distance:
            progress_at, progress_pos = t, np.array([x, y])
        elif t - progress_at > rules.stuck_seconds:
            outcome, reason = RunOutcome.STUCK, f"no {rules.stuck_distance} m of progress in {rules.stuck_seconds} s"
            break
    record = _record(trial, method, setting, sim, np.array(path), outcome, reason, t, least_clearance, rules,
                     keep_path, pipeline.controller.recoveries)
    errors = trajectory_errors(np.array(truth_path), np.array(estimate_path))
    record.update(ride_comfort(np.array(speeds), dt, stops.spans(t)), safety_interventions=int(interventions),
                  protective_stops=int(stops.count), stops_braked=int(stops.braked),
                  pose_ate_m=round(errors.ate_rmse, 4), pose_max_m=round(errors.ate_max, 4),
                  pose_rpe_m=round(errors.rpe_rmse, 4), odometry_jumps=int(sim.odometry.jumps),
                  registrations=int(localization.localizer.applied))
    return record


def _record(trial, method, setting, sim, path, outcome, reason, t, least_clearance, rules, keep_path,
            recoveries) -> dict:
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    geometry = setting.slope[1]
    col, row = geometry.world_to_cell(path[:, 0], path[:, 1])
    ok = geometry.contains_cell(col, row)
    met = setting.truth[row[ok], col[ok]]
    success = outcome is RunOutcome.SUCCESS
    chair = sim.chair
    record = {
        **{k: v for k, v in asdict(trial).items() if k not in ("start", "goal", "goal_reachable", "route_peak_risk")},
        "goal_reachable": int(trial.goal_reachable),
        "route_peak_risk": trial.route_peak_risk if trial.route_peak_risk >= 0.0 else "",
        "method": method, "outcome": outcome.value, "success": int(success),
        "reason": reason,  # the controller's own words where it ended the run, or the study's rule
        "path_m": round(length, 3), "shortest_m": round(setting.optimal, 3),
        "spl": round(setting.optimal / max(length, setting.optimal), 4) if success else 0.0,
        "clearance_m": round(least_clearance, 4) if math.isfinite(least_clearance) else 0.0,
        "collisions": int(chair.contacts), "collided": int(chair.contacts > 0),
        **{kind.column: n for kind, n in chair.contact_counts().items()},
        "person_contacts": chair.contacts_by["person"],
        "recoveries": int(recoveries),
        "high_risk_entry": int((met > 100.0 * rules.high_risk).any()),
        "peak_risk": round(float(met.max()) / 100.0, 4) if met.size else 0.0,
        "time_s": round(t, 2),
    }
    if keep_path:
        record["path"] = path
    return record
