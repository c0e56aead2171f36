"""What the demo records of its missions over DDS: a rosbag2 (``demo.mcap``) of the layers, the fused map,
the route, the MPPI plan, the pose, the commands, the mission status and the cameras (every frame as
image_transport's compressed colour and compressedDepth depth, as a field bag holds them, or raw at a
reduced rate);
per mission the layers as mosaics on the site's grid with the driven path (a PNG), and the measures of
the summary table (path length, time, least clearance, peak fused risk on the path, collisions, ride
comfort, the safety monitor's stops)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from lrm_nav.core.grid import GridGeometry, resample
from lrm_nav.core.mission import stall_count
from lrm_nav.core.safety import ProtectiveStops
from lrm_nav.sim.chair import Contact

LAYERS = ("slope", "terrain", "static", "dynamic", "fused")
CAMERA_EVERY = 5  # raw: one camera frame in five goes into the bag (1 Hz of field_sim's 5 Hz)
# How the bag holds the cameras: every frame compressed (a field bag, replayable into the layers), or raw
# frames at 1 / CAMERA_EVERY of the rate (a fifth of the disk of raw at full rate, not replayable as live).
CAMERA_RECORDINGS = ("compressed", "reduced")
UNKNOWN_COLOUR = "#c9d3e6"  # a pale blue
# Ride comfort is measured on the chair's speed at the study's control period.
COMFORT_DT = 0.1  # s
MAX_STOPS_LOGGED = 100  # a mission's protective stops listed in summary.json (all are counted)
MAX_SPEED_SAMPLES = 200_000  # over an hour of /odom at 50 Hz: a bound, not a limit a mission meets


def comfort_of(samples, stops=()) -> dict:
    """Ride comfort (core.q500m.ride_comfort) of (t, forward speed) samples, resampled every COMFORT_DT s,
    with the jerk away from the protective ``stops`` ((begin, end) times on the samples' clock)."""
    from lrm_nav.core.q500m import ride_comfort

    if len(samples) < 3:
        return ride_comfort(np.zeros(1), COMFORT_DT, stops)
    t, v = np.array(samples).T
    grid = np.arange(t[0], t[-1], COMFORT_DT)
    return ride_comfort(np.interp(grid, t, v), COMFORT_DT, stops, t0=float(t[0]))


def pose_errors(compared) -> dict:
    """ATE (RMSE and worst) and RPE of the stack's pose against the truth over a mission (``MissionResult.
    compared``), with evo; empty without a truth to compare with."""
    from lrm_nav.sim.trajectory_error import trajectory_errors

    if len(compared) < 2:
        return {"pose_ate_m": None, "pose_max_m": None, "pose_rpe_m": None}
    rows = np.asarray(compared, dtype=np.float64)
    errors = trajectory_errors(rows[:, [0, 1, 2, 3]], rows[:, [0, 4, 5, 6]])
    return {"pose_ate_m": round(errors.ate_rmse, 3), "pose_max_m": round(errors.ate_max, 3),
            "pose_rpe_m": round(errors.rpe_rmse, 3)}


def bag_topics(cameras, camera_recording: str = "compressed") -> dict:
    """{topic: Recorded} of what demo.mcap holds, each subscribed with the QoS its publisher offers;
    ``camera_recording`` one of CAMERA_RECORDINGS."""
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
    from nav_msgs.msg import OccupancyGrid, Odometry, Path as PathMsg
    from rclpy.qos import QoSProfile, qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, CompressedImage, Image
    from std_msgs.msg import String

    from lrm_nav.io.bags import Recorded
    from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS

    topics = {f"/lrm/risk/{name}": Recorded(OccupancyGrid, LATCHED_QOS if name in ("slope", "static") else LIVE_QOS)
              for name in LAYERS}
    topics.update({"/lrm/route": Recorded(PathMsg, LIVE_QOS), "/lrm/mppi/plan": Recorded(PathMsg, LIVE_QOS),
                   "/odom": Recorded(Odometry, LIVE_QOS), "/lrm/pose": Recorded(PoseWithCovarianceStamped, LIVE_QOS),
                   "/lrm/sim/truth": Recorded(PoseStamped, LIVE_QOS), "/cmd_vel": Recorded(Twist, LIVE_QOS),
                   "/cmd_vel_nav": Recorded(Twist, LIVE_QOS), "/lrm/safety/state": Recorded(String, LIVE_QOS),
                   "/lrm/mission/status": Recorded(String, LIVE_QOS),
                   "/goal_pose": Recorded(PoseStamped, QoSProfile(depth=10))})
    try:  # the frames (odom -> base_link, map -> odom, the camera mounts), where tf2_msgs is built
        from tf2_msgs.msg import TFMessage

        from lrm_nav.io.tf_buffer import tf_qos, tf_static_qos

        topics.update({"/tf": Recorded(TFMessage, tf_qos()), "/tf_static": Recorded(TFMessage, tf_static_qos())})
    except ImportError:
        pass
    if camera_recording not in CAMERA_RECORDINGS:
        raise ValueError(f"camera_recording must be one of {', '.join(CAMERA_RECORDINGS)}, got {camera_recording!r}")
    for ns in cameras:
        base = "/" + ns.strip("/")
        if camera_recording == "compressed":
            topics.update({
                f"{base}/color/image_raw/compressed": Recorded(CompressedImage, qos_profile_sensor_data),
                f"{base}/depth/image_raw/compressedDepth": Recorded(CompressedImage, qos_profile_sensor_data),
                f"{base}/color/camera_info": Recorded(CameraInfo, qos_profile_sensor_data)})
            continue
        topics.update({f"{base}/color/image_raw": Recorded(Image, qos_profile_sensor_data, CAMERA_EVERY),
                       f"{base}/depth/image_raw": Recorded(Image, qos_profile_sensor_data, CAMERA_EVERY),
                       f"{base}/color/camera_info": Recorded(CameraInfo, qos_profile_sensor_data, CAMERA_EVERY)})
    return topics


class MissionRecorder:
    """Subscribes to the layers, the pose and the sim's ground truth, and records the bag; ``begin``/``end``
    bracket a mission. ``walls``: the tents' wall boxes (xmin, xmax, ymin, ymax), drawn on the pictures.
    ``bag_limit_mb`` and ``rotate``: the bag's size limit (io.bags.TopicRecorder); ``pictures`` false keeps
    no per-mission mosaics (a soak run's missions would each hold five site-sized grids); ``camera_recording``
    how the cameras go into the bag (CAMERA_RECORDINGS)."""

    def __init__(self, node, site: GridGeometry, walls, bag_path=None, cameras=(), bag_limit_mb=None,
                 rotate: bool = False, pictures: bool = True, camera_recording: str = "compressed"):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid, Odometry
        from std_msgs.msg import Float32, Int32, Int32MultiArray, String

        from lrm_nav.io.bags import TopicRecorder
        from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS

        self.site = site
        self.walls = list(walls)
        self.mosaic = {name: np.full(site.shape, np.nan, dtype=np.float32) for name in LAYERS}
        self.contacts = 0
        self.contacts_by = (0,) * len(Contact)  # /lrm/sim/contacts_by: events so far, in sim.chair.Contact's order
        self.clearance = math.inf
        self.pose = None
        self.fused_at_chair = 0.0
        self.speeds: list = []  # (t, forward speed) from /odom during the mission
        self.stops = ProtectiveStops()  # the safety monitor's protective stops during the mission
        self.stop_log: list = []  # each stop begun: when (s into the mission), the chair's speed, the reason
        self._begun = 0.0
        self._velocity = (0.0, 0.0)  # the chair's newest (forward, yaw rate) from /odom
        self.rows: list = []
        self.images: list = []
        self.pictures = pictures
        self.bag = TopicRecorder(node, bag_path, bag_topics(cameras, camera_recording), max_mb=bag_limit_mb,
                                 rotate=rotate) if bag_path else None
        for name in LAYERS:
            qos = LATCHED_QOS if name in ("slope", "static") else LIVE_QOS
            node.create_subscription(OccupancyGrid, f"/lrm/risk/{name}", lambda m, n=name: self._on_grid(n, m), qos)
        node.create_subscription(Odometry, "/odom", self._on_odom, 10)
        node.create_subscription(PoseStamped, "/lrm/sim/truth", self._on_truth, LIVE_QOS)
        node.create_subscription(Int32, "/lrm/sim/contacts", lambda m: setattr(self, "contacts", m.data), 10)
        node.create_subscription(Int32MultiArray, "/lrm/sim/contacts_by",
                                 lambda m: setattr(self, "contacts_by", tuple(m.data)[:len(Contact)]), 10)
        node.create_subscription(Float32, "/lrm/sim/clearance", self._on_clearance, 10)
        node.create_subscription(String, "/lrm/safety/state", self._on_safety, LIVE_QOS)
        self._clock = node.get_clock()

    def _on_grid(self, name, msg) -> None:
        from lrm_nav.io.grid_msg import GridMessageError, grid_from_msg

        try:
            risk, geometry = grid_from_msg(msg)
        except GridMessageError:
            return
        pasted = resample(risk, geometry, self.site)
        known = np.isfinite(pasted)
        self.mosaic[name][known] = pasted[known]
        if name == "fused" and self.pose is not None:
            col, row = geometry.world_to_cell(self.pose[0], self.pose[1])
            if geometry.contains_cell(col, row):
                self.fused_at_chair = max(self.fused_at_chair, float(risk[int(row), int(col)]) / 100.0)

    def _on_truth(self, msg) -> None:
        self.pose = (msg.pose.position.x, msg.pose.position.y)  # where the chair truly is, for its fused risk

    def _on_odom(self, msg) -> None:
        self._velocity = (float(msg.twist.twist.linear.x), float(msg.twist.twist.angular.z))
        if len(self.speeds) < MAX_SPEED_SAMPLES:
            self.speeds.append((self._now(), msg.twist.twist.linear.x))

    def _on_safety(self, msg) -> None:
        import json

        try:
            status = json.loads(msg.data)
        except ValueError:
            return
        if isinstance(status, dict):  # anything else is not the monitor's: nothing to count
            now = self._now()
            if self.stops.update_status(now, status, self._velocity) and len(self.stop_log) < MAX_STOPS_LOGGED:
                v, w = (round(x, 2) if math.isfinite(x) else None for x in self._velocity)  # strict JSON
                self.stop_log.append({"t_s": round(now - self._begun, 1), "speed": v, "yaw_rate": w,
                                      "reason": str(status.get("reason", ""))[:120]})

    def _now(self) -> float:
        return self._clock.now().nanoseconds * 1e-9

    def _on_clearance(self, msg) -> None:
        self.clearance = min(self.clearance, float(msg.data))

    def begin(self, name: str) -> None:
        self._contacts0 = self.contacts
        self._contacts_by0 = self.contacts_by
        self.clearance = math.inf
        self.fused_at_chair = 0.0
        self.speeds = []
        self.stops = ProtectiveStops()
        self.stop_log = []
        self._begun = self._now()

    def end(self, result) -> None:
        path = np.array([(x, y) for _, x, y, _ in result.path]) if result.path else np.zeros((0, 2))
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        self.rows.append({
            "mission": result.name, "reached": result.reached, "time_s": round(result.ended - result.started, 1),
            "path_m": round(length, 2), "min_clearance_m": round(self.clearance, 2) if math.isfinite(self.clearance) else None,
            "peak_fused_risk": round(self.fused_at_chair, 2), "collisions": self.contacts - self._contacts0,
            **{kind.value: now - then for kind, now, then in zip(Contact, self.contacts_by, self._contacts_by0)},
            **comfort_of(self.speeds, self.stops.spans(self._now())), "safety_stops": self.stops.count,
            "stops_braked": self.stops.braked,
            "stops": list(self.stop_log),
            **pose_errors(result.compared),
            "stalls": stall_count(result.recoveries), "recoveries": [step.reason for step in result.recoveries],
            "reason": result.reason})
        if self.pictures:
            self.images.append((result.name, {k: v.copy() for k, v in self.mosaic.items()}, path, list(result.goals)))

    def close(self) -> None:
        if self.bag is not None:
            self.bag.close()

    def write(self, folder) -> list:
        """One PNG per mission: a panel per layer and the fused map, in metres, with a colour bar, unknown
        cells apart from risk 0, the tents, the driven path, its start and its goals. Returns their paths."""
        return [str(mission_picture(Path(folder) / f"{name}.png", name, mosaic, self.site, self.walls, path, goals))
                for name, mosaic, path, goals in self.images]


def mission_picture(path: Path, name: str, mosaic: dict, site: GridGeometry, walls, driven, goals) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch, Rectangle

    extent = (site.origin_x, site.origin_x + site.width * site.resolution,
              site.origin_y, site.origin_y + site.height * site.resolution)
    cmap = plt.get_cmap("RdYlGn_r").with_extremes(bad=UNKNOWN_COLOUR)  # unknown: unlike any risk
    fig, axes = plt.subplots(2, 3, figsize=(16.0, 8.4), layout="constrained")
    for ax, layer in zip(axes.flat, LAYERS):
        image = ax.imshow(np.ma.masked_invalid(mosaic[layer]), origin="lower", extent=extent, cmap=cmap, vmin=0,
                          vmax=100, interpolation="nearest")
        for xmin, xmax, ymin, ymax in walls:
            ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, facecolor="black", edgecolor="none"))
        if len(driven) > 1:
            ax.plot(driven[:, 0], driven[:, 1], color="#1f3fff", lw=1.8, label="driven path")
            ax.plot(*driven[0], "o", color="#1f3fff", ms=7, mec="white", label="start")
        for i, (gx, gy) in enumerate(goals):
            ax.plot(gx, gy, "*", color="#ff00c8", ms=13, mec="black", label="goal" if i == 0 else None)
        ax.set_title(f"{layer}" + (" (what the controller plans over)" if layer == "fused" else " layer"))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    legend = axes.flat[-1]
    legend.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    handles += [Patch(facecolor=UNKNOWN_COLOUR, label="unknown (never seen)"), Patch(facecolor="black", label="tent walls")]
    legend.legend(handles=handles, loc="center", fontsize=11, title=f"mission: {name}")
    fig.colorbar(image, ax=list(axes.flat[:5]), shrink=0.7, label="risk (0 safe, 100 lethal)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
