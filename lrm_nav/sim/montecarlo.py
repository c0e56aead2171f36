"""The paired Monte-Carlo evaluation of the fusion methods (the paper's Table I), without DDS.

Each run drives the same core code the nodes run, in one process, stepping simulated time: the world of
the trial, its simulated seat-rail cameras, the terrain and dynamic layers built from them, the slope
layer from the world's DEM and the static layer from its structure cloud and keep-outs, fusion by the
method under test, the route and MPPI over the fused map (the route with the same method; for ``none``
obstacles only), and the pymunk chair behind the Q500M envelope. Run i at density rho uses the same world,
people and mission for every method.
"""

from __future__ import annotations

import functools
import math
import zlib
from dataclasses import asdict, dataclass

import numpy as np

from lrm_nav.core.camera import DepthCamera, Intrinsics, Pose3, rotation_quaternion
from lrm_nav.core.fused_map import FusionSettings, RiskFuser
from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.layers.dynamic import DynamicMapper
from lrm_nav.core.layers.slope import horn_slope_deg, slope_tiers
from lrm_nav.core.layers.static import apply_keepouts, static_grid
from lrm_nav.core.layers.terrain import CostTable, TerrainMapper
from lrm_nav.core.mppi.controller import REACHED, ControllerSettings, NavigationController
from lrm_nav.core.mppi.route import plan_route
from lrm_nav.core.q500m import CommandGate, Envelope, Footprint
from lrm_nav.sim.cameras import camera_pose, render
from lrm_nav.sim.chair import SimulatedChair, ground_quaternion
from lrm_nav.sim.hospital import PERSON_RADIUS, Crowd, World, generate_world
from lrm_nav.sim.metrics import clearance

PROFILES = ("intake", "transfer", "egress")
METHODS = ("noisy_or", "max", "log_odds", "none")
RESOLUTION = 0.3
HIGH_RISK = 30.0  # ground-truth risk above 0.3 is a high-risk zone (the paper's threshold)
MOUNTS = {"cam_left": ([0.30, 0.28, 0.60], [0.0, 0.35, 0.0]), "cam_right": ([0.30, -0.28, 0.60], [0.0, 0.35, 0.0])}


@dataclass(frozen=True)
class Trial:
    """One paired run: the world (seed, rho) and the mission, the same for every method."""

    index: int
    rho: float
    world_seed: int
    profile: str
    start: tuple  # (x, y, yaw)
    goal: tuple  # (x, y)


@dataclass
class RunSettings:
    camera_size: tuple = (40, 30)
    camera_hfov_deg: float = 90.0
    camera_period: float = 0.2  # s: 5 Hz cameras
    control_period: float = 0.1  # s: the controller's 10 Hz
    physics_steps: int = 5  # per control period
    speed_for_timeout: float = 0.25  # m/s: a run times out after shortest path / this + 30 s
    stuck_seconds: float = 25.0  # no 0.3 m of progress in this long: stuck


def _zone_point(world: World, zone: str, rng) -> tuple:
    """A random point in the middle of a zone where a chair can stand: no slope patch steeper than
    ``STANDING_SLOPE_DEG`` within ``STANDING_ROOM`` m (a patient is not met on a 20 degree bank)."""
    z = world.layout["zones"][zone]
    for _ in range(100):
        point = (float(z["center"][0] + rng.uniform(-0.3, 0.3) * z["size"][0]),
                 float(z["center"][1] + rng.uniform(-0.3, 0.3) * z["size"][1]))
        if _standable(world, point):
            return point
    return float(z["center"][0]), float(z["center"][1])


STANDING_SLOPE_DEG = 15.0
STANDING_ROOM = 1.2


def _standable(world: World, point) -> bool:
    angles = np.linspace(0.0, 2.0 * math.pi, 12, endpoint=False)
    for r in (0.0, STANDING_ROOM / 2.0, STANDING_ROOM):
        for a in angles[: 1 if r == 0.0 else None]:
            _, gx, gy = world.ground_at(point[0] + r * math.cos(a), point[1] + r * math.sin(a))
            if math.degrees(math.atan(math.hypot(gx, gy))) >= STANDING_SLOPE_DEG:
                return False
    return True


def make_trials(runs: int, densities, seed: int = 0) -> list[Trial]:
    """``runs`` trials per density; profiles in turn, random start and goal within each profile."""
    trials = []
    for rho in densities:
        for i in range(runs):
            world_seed = zlib.crc32(f"{seed}-{rho}-{i}".encode()) & 0x7FFFFFFF
            rng = np.random.default_rng(world_seed + 1)
            world = generate_world(world_seed, rho)
            tents = list(world.tents)
            profile = PROFILES[i % 3]
            if profile == "intake":
                start, goal = _zone_point(world, "triage", rng), tents[int(rng.integers(4))].inside
            elif profile == "transfer":
                a, b = rng.choice(4, size=2, replace=False)
                start, goal = tents[int(a)].inside, tents[int(b)].inside
            else:
                start, goal = tents[int(rng.integers(4))].inside, _zone_point(world, "discharge", rng)
            yaw = math.atan2(goal[1] - start[1], goal[0] - start[0])
            trials.append(Trial(i, float(rho), world_seed, profile, (start[0], start[1], yaw), tuple(goal)))
    return trials


def _cost_table() -> CostTable:
    from lrm_nav.io.paths import read_config

    classes = read_config("ade20k_costs.yaml")["classes"]
    return CostTable.from_mapping(classes)


def site_grid(world: World) -> GridGeometry:
    """The site's grid, on the rolling windows' lattice (origin a multiple of the resolution), so that
    fusing a site layer into a window is a slice copy."""
    xmin, ymin, xmax, ymax = world.extent
    x0, y0 = math.floor(xmin / RESOLUTION) * RESOLUTION, math.floor(ymin / RESOLUTION) * RESOLUTION
    return GridGeometry.covering(x0, y0, xmax, ymax, RESOLUTION)


def precomputed_layers(world: World, site: GridGeometry):
    """The slope layer (Horn slope of the world's 0.5 m DEM, tiers) and the static layer (its structure
    cloud in the clearance band, keep-outs lethal), on the site grid: what slope_layer and static_layer
    would publish."""
    from lrm_nav.core.grid import resample

    dem = GridGeometry.covering(site.origin_x - 1, site.origin_y - 1, site.origin_x + site.width * site.resolution + 1,
                                site.origin_y + site.height * site.resolution + 1, 0.5)
    x, y = dem.cell_centers()
    slope = slope_tiers(horn_slope_deg(world.ground(x, y)[0], 0.5, 0.5))
    static = apply_keepouts(static_grid(world.structure_points(), site, 0.05, 1.80), site, world.keepouts)
    return resample(slope, dem, site), static


def shortest_path_length(world: World, site: GridGeometry, static: np.ndarray, start, goal) -> float:
    """l of SPL: the shortest collision-free path in the layout (walls and keep-outs, inflated by the chair's
    half-width), ignoring risk."""
    mu = np.where(static >= 100.0, 1.0, 0.0).astype(np.float32)
    route = plan_route(mu, site, start[:2], goal, Footprint().width / 2.0, risk_weight=0.0, clearance_weight=0.0)
    if route is None:
        return math.hypot(goal[0] - start[0], goal[1] - start[1])
    pts = np.vstack([start[:2], route, goal])
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())


@functools.lru_cache(maxsize=2)
def trial_setting(trial: Trial):
    """(world, site grid, slope, static, ground-truth risk, l of SPL): what every method's run of a trial
    shares, built once per trial and process (the study hands a worker all methods of a trial together).
    The arrays are read-only: no run may change what the next one starts from."""
    world = generate_world(trial.world_seed, trial.rho)
    site = site_grid(world)
    slope, static = precomputed_layers(world, site)
    truth = world.true_risk(site)
    for layer in (slope, static, truth):
        layer.setflags(write=False)
    return world, site, slope, static, truth, shortest_path_length(world, site, static, trial.start, trial.goal)


def run_trial(trial: Trial, method: str, settings: RunSettings | None = None, keep_path: bool = False,
              max_time: float = 0.0) -> dict:
    """Drive one trial with ``method``; returns its record (metrics, and the path if asked)."""
    settings = settings or RunSettings()
    world, site, slope, static, truth, optimal = trial_setting(trial)
    envelope = Envelope()
    gate = CommandGate(envelope, 0.5)
    chair = SimulatedChair(world.scenario(), trial.start)
    intrinsics = Intrinsics.from_fov(*settings.camera_size, math.radians(settings.camera_hfov_deg))
    cameras = {ns: DepthCamera(Pose3.from_xyz_rpy(*m)) for ns, m in MOUNTS.items()}
    terrain = TerrainMapper(_cost_table(), 10.0, RESOLUTION, 5.0, 0.3, 8.0)
    dynamic = DynamicMapper(10.0, RESOLUTION)
    dynamic.set_static(static, site)
    fuser = RiskFuser(FusionSettings(method=method, required_layers=()))
    fuser.update("slope", slope, site, 0.0)
    fuser.update("static", static, site, 0.0)
    controller = NavigationController(ControllerSettings(route_method=method))
    controller.set_precomputed("slope", slope, site)
    controller.set_precomputed("static", static, site)
    controller.set_goal(*trial.goal)

    timeout = optimal / settings.speed_for_timeout + 30.0
    if max_time:
        timeout = min(timeout, max_time)
    dt = settings.control_period
    physics_dt = dt / settings.physics_steps
    boxes = world.wall_boxes()
    crowd = Crowd(world.people)
    t, next_frame = 0.0, 0.0
    path = [trial.start[:2]]
    least_clearance = math.inf
    progress_at, progress_pos = 0.0, np.array(trial.start[:2])
    outcome = "timeout"
    while t < timeout:
        x, y, yaw = chair.pose
        z, gx, gy = world.ground_at(x, y)
        q = ground_quaternion(yaw, gx, gy)
        base = Pose3(rotation_quaternion(*q), np.array([x, y, z]))
        if t >= next_frame:
            for camera in cameras.values():
                depth, labels, _ = render(world, camera_pose(base, camera.mount), intrinsics, t,
                                          people=crowd.positions(), colour=False)
                terrain.add_frame(camera, labels, depth, intrinsics, base, t)
                dynamic.add_frame(camera, depth, intrinsics, base, t)
            next_frame += settings.camera_period
            fuser.update("terrain", *terrain.window(x, y, t), t)
            fuser.update("dynamic", *dynamic.window(x, y, t), t)
        mu, window = fuser.fuse_at(x, y)
        controller.set_fused(mu, window)
        decision = controller.step((x, y, yaw), chair.velocity, t)
        if decision.state == REACHED:
            outcome = "success"
            break
        gate.accept(*decision.command, t)
        # The people walk at 10 Hz; their bodies glide to the new places over the physics steps.
        people = crowd.advance(dt, (x, y))
        chair.set_people(people, PERSON_RADIUS, dt)
        for _ in range(settings.physics_steps):
            chair.step(*gate.wheels(t, physics_dt), physics_dt)
            t += physics_dt
        x, y, yaw = chair.pose
        path.append((x, y))
        least_clearance = min(least_clearance, clearance((x, y, yaw), boxes, people, PERSON_RADIUS))
        if math.hypot(x - progress_pos[0], y - progress_pos[1]) > 0.3:
            progress_at, progress_pos = t, np.array([x, y])
        elif t - progress_at > settings.stuck_seconds:
            outcome = "stuck"
            break
    path = np.array(path)
    length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
    col, row = site.world_to_cell(path[:, 0], path[:, 1])
    ok = site.contains_cell(col, row)
    met = truth[row[ok], col[ok]]
    success = outcome == "success"
    record = {
        **{k: v for k, v in asdict(trial).items() if k not in ("start", "goal")},
        "method": method, "outcome": outcome, "success": int(success),
        "path_m": round(length, 3), "shortest_m": round(optimal, 3),
        "spl": round(optimal / max(length, optimal), 4) if success else 0.0,
        "clearance_m": round(least_clearance, 4) if math.isfinite(least_clearance) else 0.0,
        "collisions": int(chair.contacts), "collided": int(chair.contacts > 0),
        "structure_contacts": chair.contacts_by["structure"], "person_contacts": chair.contacts_by["person"],
        "high_risk_entry": int((met > HIGH_RISK).any()),
        "peak_risk": round(float(met.max()) / 100.0, 4) if met.size else 0.0,
        "time_s": round(t, 2),
    }
    if keep_path:
        record["path"] = path
    return record
