"""docs/INTERFACES.md, generated: the conventions, then every executable with its topics (from
``executables.TOPICS``) and its parameters (from its settings class), so the document cannot drift from
the code. ``scripts/interfaces_doc`` writes it; ``--check`` fails when the file is out of date."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lrm_nav.core.settings import CameraMount, parameters
from lrm_nav.executables import EXECUTABLES, QOS, SERVICES, TOPICS, settings_class

DOC = Path(__file__).resolve().parents[2] / "docs" / "INTERFACES.md"

# What each executable is, in a line.
WHAT = {
    "slope_layer": "terrain slope tiers from a GeoTIFF DEM (rasterio, any CRS), published once, latched",
    "static_layer": "static obstacles from a prior map (PLY file and/or a PointCloud2) and keep-out zones, latched",
    "terrain_layer": "semantic traversability from RGB-D: SegFormer (or a segmentation topic), a cost per "
                     "ADE20K class, back-projected onto the live window",
    "dynamic_layer": "moving hazards from the live depth stream, less the static map",
    "risk_fusion": "the four layers fused onto the live window around the chair",
    "mppi_controller": "a global route and risk-aware MPPI over the fused map towards /goal_pose",
    "q500m_base": "the Q500M base driver: the envelope, ride comfort and the watchdog, obeying only allowed "
                  "publishers and braking on /lrm/estop, then the fake (pymunk) or LUCI backend",
    "safety_monitor": "the chair's own guard between planner and wheels: /cmd_vel_nav in, /cmd_vel out, through "
                      "the emergency stop, stale sources, stop, approach and slowdown zones on raw depth, tilt and "
                      "lost localisation",
    "localizer": "the chair's pose in map on /lrm/pose: /odom carried by registrations of every camera's depth "
                 "against the prior map (small_gicp), its covariance growing between them",
    "field_sim": "the simulated field hospital in place of the chair and its cameras (demo, tests); its "
                 "odometry drifts as a real chair's does (sim.odometry), its truth on /lrm/sim/truth",
    "bag_replay": "plays a rosbag2 (mcap or sqlite3) with its recorded timing, as ros2 bag play does",
}

PREAMBLE = """\
# lrm_nav — interfaces

What a user, a launch setup, a recorded bag or another ROS 2 node sees of this package: topics, message
types, QoS, frames and every parameter with its default, unit and meaning. Generated from the code
(`lrm_nav/executables.py` and each executable's settings class) by `scripts/interfaces_doc`; a test
fails when this file is out of date.

## Conventions

- Units and axes follow REP 103 (metres, radians, seconds; x forward, y left, z up). Frames follow REP
  105: `base_link` is the wheelchair's centre between the drive wheels on the ground; `world_frame`
  (parameter, default `map`) is the site's fixed frame: every grid, the goals, the DEM and the prior map
  are in it. `odom_frame` (default `odom`) is the odometry's own: it starts at the identity where the chair
  starts and drifts, as wheel and visual odometry do. Each camera's mount on `base_link` is a parameter
  (`<ns>.xyz`, `<ns>.rpy`: the camera body frame, x forward, z up; the optical rotation is applied by the
  nodes).
- Pose, frames and goals: `/odom` (`nav_msgs/Odometry`, frame `odom_frame`, child `base_link`) gives the
  chair's velocity and its motion over a moment; nothing is placed in the map by it. The chair's pose in
  `world_frame` comes on `pose_topic` (default `/lrm/pose`, `geometry_msgs/PoseWithCovarianceStamped`) from
  `localizer`: the odometry carried by a correction that each good registration of every camera's live
  depth against the prior map (the static layer's PLY, or a `PointCloud2` on `cloud_topic`) renews
  (small_gicp's GICP); between registrations its covariance grows with the distance driven. A registration
  that is degenerate (too few points, open ground; one wall in view corrects only across that wall), poor,
  or whose correction lies beyond the gate (`gate_sigmas`) or `max_correction` is said on `/diagnostics`
  and in the log and not applied; an odometry jump faster than the chair can move is held. Every node takes
  its pose from `pose_topic` (a frame not `world_frame` is refused); each camera frame is placed at the
  pose of its own stamp. RTAB-Map's `localization_pose` or AMCL's `amcl_pose`, which come on an update
  only, feed the stack through the localizer (`external_pose_topic`, with `registration: false` or beside
  it): each message is the correction at its stamp, `/lrm/pose` goes on at the odometry's rate. The safety monitor reads the
  pose's covariance for its lost rule (`max_pose_variance`, `pose_timeout`) and `/odom` for the rest.
  `/lrm/sim/truth` (`geometry_msgs/PoseStamped`, `world_frame`) is the simulated chair's true pose, for the
  metrics alone: no node of the stack subscribes to it.
- Transforms (`tf2_msgs/msg/TFMessage`): `odom_frame -> base_link` on `/tf` from the base drivers
  (`q500m_base`'s fake backend, `field_sim`) at their odometry rate; `world_frame -> odom_frame` on `/tf` from
  `localizer` (as AMCL and RTAB-Map give it); each camera's optical frame (the `frame_id` its camera_info
  names) under `base_link` on `/tf_static` from a driver or a URDF, which `dynamic_layer`, `safety_monitor`
  and `localizer` then place the camera by; for a camera no one places, `safety_monitor` publishes
  camera_rig.yaml's mount there itself (`publish_rig_tf`), so RViz and Foxglove show the rig (`terrain_layer`
  places its cameras by camera_rig.yaml). The buffer (`lrm_nav/io/tf_buffer.py`) interpolates between stamps
  and answers "too old" and "not yet" as tf2 does; it refuses a transform with a NaN, a quaternion not of
  norm 1 (within tf2's 0.01), a frame its own parent, a second parent, a loop, or a stamp an hour from now.
  tf2_msgs and nav2_msgs are built from `interfaces/` (their upstream Jazzy definitions) by
  `scripts/build_interfaces`, which `scripts/setup` runs; a ROS install's `ros-jazzy-tf2-msgs` and
  `ros-jazzy-nav2-msgs` serve instead.
- Goals: `navigate_to_pose` (`nav2_msgs/action/NavigateToPose`, Jazzy's), served by `mppi_controller`: a goal
  (its `pose` in `world_frame`; `behavior_tree` is ignored) starts a mission; feedback about 5 times a second
  with `current_pose`, `distance_remaining` (along the route), `navigation_time`, `estimated_time_remaining`
  and `number_of_recoveries`; the result succeeds when the goal is reached, or is aborted with the
  controller's reason as `error_msg` (`error_code` 9002, Nav2's later TF_ERROR, for a goal in another frame;
  9000, its UNKNOWN, otherwise); cancel stops the chair; a new goal, or one on `/goal_pose` (RViz's plain
  goal tool), preempts the one under way. The bring-up's mission runner (and the console's) sends its goals
  this way: a mission's goals before its last (a tent's doorstep) are via points, passed once the
  stack's pose is within 0.5 m (Nav2's RemovePassedGoals radius) by sending the next goal, which preempts
  it, so the chair does not stop there; only the last goal is stopped at (`goal_tolerance`).
- Every layer and the fused map is a `nav_msgs/OccupancyGrid` in `world_frame`: 0..100 is risk (0 safe,
  100 lethal), -1 unknown (never observed). Live windows are `window_size` metres square at
  `resolution` (10.0 m at 0.30 m: 34 cells a side) centred on the chair, their origin snapped to a
  multiple of `resolution` so that windows of different layers line up cell for cell (Nav2's rolling
  window). The precomputed maps (slope, static) cover `extent` and are latched.
- Slope tiers (degrees, `tier_bounds` / `tier_risks`): below 5 -> 0; 5 to 8 -> 50; 8 to 20 -> 80; 20 and
  above -> 100.
- Fusion (`risk_fusion`, parameter `method`; mu_i = R_i / 100):

  | method | mu_fused |
  | --- | --- |
  | `noisy_or` (default) | 1 - prod_i (1 - mu_i) |
  | `max` | max_i mu_i (the Nav2 layered-costmap default) |
  | `log_odds` | Bayesian evidence against a common prior p0 = `log_odds_prior`: sigmoid(l0 + sum_i (logit(m_i) - l0)), l0 = logit(p0), m_i = mu_i clamped to [p0, 1 - `log_odds_eps`]: a layer at or below the prior adds no evidence, one hazard alone comes out as itself, agreeing hazards reinforce each other |
  | `none` | 0 everywhere (the risk-unaware baseline) |

  Under every method a cell where the static or dynamic layer is lethal (100) stays 100. Unknown cells
  count as `unknown_risk`. A live layer older than `stale_timeout` stops the fused map (said once, in the
  log and on `/diagnostics`) until it is fresh again, so that the controller's watchdog stops the chair;
  the layers in `required_layers` must have arrived before the first fused map.
- Control: MPPI's rollout cost is the sum of its critics (`critics`), the paper's being
  J_k = sum_t mu_fused(x_t, y_t) + `terminal.weight` |p_H - p_goal| + `heading.weight` wrap(theta_goal_bearing
  - theta_H)^2. The controller sends a zero `Twist` and holds still with no goal, at the goal, when every
  way is blocked, or when the fused map or the pose is older than `map_timeout` / `odom_timeout`.
  `q500m_base` clamps every command to the envelope, limits acceleration, braking and jerk, brakes on a NaN
  or infinite command, and stops the chair when no command has come for `cmd_timeout`. A goal counts as
  reached when the pose is within `goal_tolerance`, less `goal_confidence` sigmas of the pose's covariance
  (down to half the tolerance).
- Cameras: per camera namespace in `cameras`, as the Orbbec and RealSense drivers publish them with depth
  aligned to colour: `<ns>/color/image_raw` (rgb8 or bgr8), `<ns>/depth/image_raw` (16UC1 millimetres or
  32FC1 metres; 0, NaN and inf are no return), `<ns>/color/camera_info`, and optionally
  `<ns>/segmentation/image_raw` (mono8 or mono16 ADE20K class ids, as a simulator's segmentation camera
  gives them). `depth_topic` names the depth topic under the namespace (the RealSense wrapper's aligned
  depth is `aligned_depth_to_color/image_raw`); with `image_transport: compressed` the camera nodes read
  image_transport's `compressed` colour (`<ns>/color/image_raw/compressed`, JPEG or PNG) and
  `compressedDepth` depth (`<ns>/<depth_topic>/compressedDepth`, PNG after its 12-byte header; 16UC1
  millimetres, or 32FC1 as quantised inverse depth), as field bags record them.
- Models: `terrain_layer`'s `model_path` is a Hugging Face SegFormer folder, or any ADE20K-150 model
  exported to ONNX (input `(N, 3, H, W)` float32 RGB, output `(N, 150, h, w)` class scores in the ADE20K
  ids) with a JSON beside it of the same name: `id2label` ({"0": "wall", ...}, checked against the cost
  table), `input_size` [H, W], `image_mean`, `image_std` (the image is scaled to 0..1, then normalised).
  `scripts/export_segformer` writes both for a SegFormer (int8 where it agrees with fp32 on real
  photos); test/data holds a trained DeepLabV3+ MobileNetV2 in this form.
- Safety: `mppi_controller` publishes `/cmd_vel_nav`; `safety_monitor` alone publishes `/cmd_vel`,
  clamped to the envelope, after its rules on raw depth, `/odom`, the localiser's pose covariance, the IMU
  and the latched `/lrm/estop` (cleared by
  `/lrm/estop/reset`); the bases obey `/cmd_vel` only while every publisher on it is in
  `allowed_cmd_publishers`, brake at `emergency_decel` on `/lrm/estop` and on the monitor's protective
  stops, and limit acceleration, braking and jerk otherwise. The dispatch console (`lrm_console`) adds no
  path around the monitor: it sends goals (`navigate_to_pose`), `/lrm/estop` and the `/lrm/estop/reset`
  call, and nothing to `/cmd_vel` or `/cmd_vel_nav` (its browser test checks the graph for it).
- Drop-offs (a kerb, a ditch, a raised floor's edge): `dynamic_layer` and `safety_monitor` read them from
  the same raw depth by the same rule and parameters: along each image column, a return that lies more than
  `max_drop` below the lowest ground of the 0.3 m before a ground return up to `max_gap_rows` rows
  nearer, and falls from that return more steeply than `max_slope_deg` (or than 0.8 of the ray's own
  descent: ground the camera could not see), marks an edge at that return (the monitor: one point per
  pair; `dynamic_layer`: and up to `reach` of the unseen ground past it). A column that has seen less than
  0.3 m of ground before a return judges no edge there (the top of a low threshold is no ground to fall
  from). `dynamic_layer` makes those cells lethal, until a frame sees the cell as level ground with no
  edge, or for `drop_decay`; the monitor's `drop` state stops the chair as `stop` does (the motion away
  allowed, clear of obstacles and edges alike; the stopping check with the reaction time and
  `emergency_decel`), and keeps an edge until a frame sees level ground just past it (no depth proves
  nothing) or the chair is `watch_distance` from it. A pixel without depth (NaN, 0) is neither a drop
  nor a floor; a camera with too few usable points is blind (`stale`). Cameras are taken to look ahead
  and down, image rows near to far from the bottom (a mount rolled over would see no edge). The
  simulator's drop-offs end a study run as `drop_off` and count on `/lrm/sim/contacts_by`.
- Input bounds: every node refuses, with one log line per cause (not per message) and a WARN on
  `/diagnostics`, and without replacing what it holds: a grid with width or height 0, a data length
  other than width x height, more than `max_grid_cells` cells, a resolution not finite or finer than
  `min_resolution_ratio` x the node's own `resolution`, an origin not finite, beyond `max_coordinate` or
  not planar, cell values outside -1..100; a pose, goal or twist with a non-finite field or beyond
  `max_coordinate`, a goal farther than `max_goal_distance` from the chair, odometry faster than
  `max_odom_speed` / `max_odom_yaw_rate`; images and clouds of an unknown encoding or layout, or larger
  than `max_image_pixels` / `max_cloud_points`, a cloud with no finite point (it would replace the map's
  obstacles with none). A refused input never counts as fresh: a layer that
  sends only refused grids goes stale.
- Lifecycle: every node is a managed node (`rclpy.lifecycle`): `configure` reads and validates the
  parameters and loads files and models, `activate` starts publishing, `deactivate` stops it (the
  controller sends one zero `Twist` first), `cleanup` frees what configure loaded. With `autostart`
  (default true) a node configures and activates itself at start; otherwise it waits for
  `<node>/change_state`. A parameter not marked "may change while running" is read at configure: while
  the node is configured a change to it is refused. `lrm_nav_bringup` is the lifecycle manager: it
  starts every node with `autostart: false`, brings them up in order (layers, fusion, controller, base),
  watches each (process alive, `<node>/get_state` active), and on a node's death or failed transition
  deactivates `mppi_controller` (the chair stops), says which node and why, restarts a dead node, and
  reactivates the controller once every node is active again.
- Parameters come from YAML files in `config/` in the standard `node_name: ros__parameters:` form: each
  node's own file (`<node>.yaml`; `q500m.yaml` for `q500m_base`), then the shared hardware files
  `camera_rig.yaml` (the mounts in `/**`; each camera node's `cameras` in its own section: the forward
  pair for `terrain_layer`, the forward pair and the side depth cameras for `dynamic_layer`,
  `safety_monitor`, `localizer` and `field_sim`) and `q500m_envelope.yaml` (the chair's envelope, `/**`), given after
  the node's own file so that a `-p name:=value` still wins.
"""


CONSOLE = """\
## Dispatch console

`lrm_console` (a console script, not a lifecycle node of the graph: a DDS client of it like RViz) serves a
page and a JSON API from the chair's laptop; `scripts/demo --console` starts the simulated stack with it and
no missions of its own (they come from the page or the API), until Ctrl-C, and prints the staff token it
made. Options: `--host` (default `127.0.0.1`; any other address only with a token configured), `--port`
(8080), `--token` or `LRM_CONSOLE_TOKEN` (at least 12 characters; made and printed when neither is set on
localhost), `--db` (the SQLite history, WAL; default `$XDG_STATE_HOME/lrm_nav/console.sqlite`), `--site` (the
layout YAML whose zones and modules are the places; default `config/field_hospital.yaml`), `--pose-topic`
(`/lrm/pose`), `--board-seconds` (5: the wait at a pickup), `--rate` (5: the page's full updates a second).

- A transport goes from the chair's place to its `from` (leaving a tent by its doorstep, entering one by
  its own), waits `--board-seconds`, then to its `to`, each leg as the bring-up's missions go
  (`navigate_to_pose` goals, the truth checked in a simulation); a leg's timeout is 40 s + 7 s per metre of
  its straight-line length. The queue goes by `priority` (0 routine to 9; higher first), then first come.
  No transport starts while the emergency stop is latched. A transport found `active` at start (the console
  crashed or was restarted) goes on from the leg it was on; stopping the console cancels the goal under way
  (the chair stops) and leaves the transport active.
- States: `queued`, `active` (with `leg`: `to pickup`, `boarding`, `to destination`), `reached`,
  `aborted` (with the mission runner's reason: the controller's, `timed out ...`, or the chair off the goal),
  `cancelled`.
- JSON API (OpenAPI at `/openapi.json`, pages at `/docs`); the token as `Authorization: Bearer <token>`:
  - `GET /api/places` `[{"name", "label", "kind": zone|module, "x", "y"}]`; `GET /api/map` the site's
    extent, tent walls, walkways, keep-outs, zones and places;
  - `GET /api/state` `{"time", "pose": {"x", "y", "yaw", "stamp"}, "route", "plan" ([[x, y], ...]), "risk"
    (the fused window: origin, resolution, width, height, data), "people" (dynamic-layer cells of risk 50 or
    more: the moving hazards the cameras see), "safety" (the monitor's JSON), "safety_words" ("stopped:
    nearest 0.30 m away (...)"), "mission" (the active transport, its `status` from `/lrm/mission/status`
    and `eta_s`), "queue", "estop", "contacts"}`;
  - `POST /api/transports` `{"from", "to", "priority", "patient"}` (token) -> `201 {"id"}`;
    `GET /api/transports/{id}` -> `{"id", "from", "to", "priority", "patient", "state", "reason", "leg",
    "created", "started", "ended", "contacts", "safety_stops"}` (unix seconds; contacts from
    `/lrm/sim/contacts_by` in a simulation, protective stops the monitor began, while it was active);
    `DELETE /api/transports/{id}` (token) cancels (409 once ended); `GET /api/transports` the history, newest
    first (`?limit=`, 200); `GET /api/transports.csv` all of it as CSV;
  - `POST /api/estop` (no token: anyone may stop the chair) publishes `/lrm/estop` true;
    `POST /api/estop/reset` (token) publishes it false and calls `/lrm/estop/reset` (409 with the monitor's
    answer when refused); `GET /api/auth` (token) checks a token;
  - refused, changing nothing: without the token where one is needed `401`; malformed JSON, a missing,
    unknown or out-of-range field `422`; an unknown place or from = to `400`; a body over 4096 bytes `413`;
    more than 20 changing requests (POST, DELETE) from one address in 10 s `429`; over 50 queued `409`.
  - `/ws` (websocket): first `{"type": "map", "map": ...}`, then `{"type": "state", "state": ...}` (as
    `GET /api/state`) `--rate` times a second and, between them, `{"type": "pose", "pose": ...}` within
    50 ms of each new pose.
"""


SOAK = """\
## The soak run

`scripts/demo --soak MINUTES` (`--chaos` allowed: a random layer node or the safety monitor killed every 30 to
90 s) runs the demo's node graph carrying missions between the site's named places (triage, staging,
discharge, the modules, through their doors) until the time is up (the mission under way then is finished),
then writes `out/soak/soak.md`, `out/soak/soak.png` (memory and rates over time) and `out/soak/soak.json`:
`{"minutes": M, "nodes": {NAME: {"rss_mb": [[t_s, mb], ...], "cpu": [[t_s, cores], ...], "lives": [t_s, ...]}},
"rates_hz": {TOPIC: [[t_s, hz], ...]}, "missions": [{"from": P, "to": Q, "outcome": "reached" | "aborted" |
"timeout" | "missed", "reason": TEXT, "time_s": T, ...}], "contacts": {"structure": N, "chair_into_person": N,
"person_into_chair": N}, "disk_mb": {"logs": L, "recording": R}, ...}`, samples every 10 s, `t_s` from the
start. Beyond the contract: `lives` (when each process of a node was first sampled: chaos restarts start new
ones), `ran_s`, per-node `log_mb`, `restarts`, `outage_count` and the newest `outages`, and per mission its
start, stalls, recoveries, path, clearance, contacts, safety stops (protective: the monitor's `protective`
begun, as the study counts them) and ride comfort (`accel_p95`, `jerk_p95`, `jerk_p95_away`: the jerk away
from the protective stops). The recording (`out/soak/recording/`)
keeps its newest two splits of `--record-limit-mb` / 2 each (default 1000 MB in all; the demo's own bag stops
at the limit instead).
"""


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float) and value != value:
        return "NaN"
    return str(value)


def _type(param) -> str:
    return f"{param.item.__name__}[]" if param.kind is tuple else param.kind.__name__


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def executable_section(name: str) -> str:
    cls = settings_class(name)
    lines = [f"### `{name}`", "", f"{WHAT[name][0].upper()}{WHAT[name][1:]}.", "",
             "| topic | type | QoS | direction | when | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for topic in TOPICS[name]:
        direction = "publishes" if topic.direction == "out" else "subscribes"
        lines.append(f"| `{topic.name}` | `{topic.type}` | {topic.qos} | {direction} | {topic.condition()} | "
                     f"{_cell(topic.meaning)} |")
    if name in SERVICES:
        lines += ["", "| service | type | meaning |", "| --- | --- | --- |"]
        lines += [f"| `{s.name}` | `{s.type}` | {_cell(s.meaning)} |" for s in SERVICES[name]]
    lines += ["", "| parameter | type | default | unit | meaning |", "| --- | --- | --- | --- | --- |"]
    for p in parameters(cls):
        dynamic = " (may change while running)" if p.dynamic and name == "risk_fusion" else ""
        lines.append(f"| `{p.name}` | {_type(p)} | `{_value(p.default)}` | {p.unit} | {_cell(p.doc)}{dynamic} |")
        if p.name == "cameras":
            for mount in parameters(CameraMount):
                lines.append(f"| `<ns>.{mount.name}` | {_type(mount)} | `{_value(mount.default)}` | {mount.unit} | "
                             f"{_cell(mount.doc)}, per camera |")
    return "\n".join(lines)


def render() -> str:
    qos = ["## QoS profiles", "", "| name | profile |", "| --- | --- |"]
    qos += [f"| {name} | {text} |" for name, text in QOS.items()]
    sections = [PREAMBLE.rstrip(), "\n".join(qos), "## Executables\n\n`ros2 run lrm_nav <name>` on a ROS 2 "
                "Jazzy install; the same console script from the Python environment elsewhere. Every parameter "
                "is read-only once the node runs, but those marked."]
    sections += [executable_section(name) for name in EXECUTABLES]
    sections.append(CONSOLE.rstrip())
    sections.append(SOAK.rstrip())
    return "\n\n".join(sections) + "\n"


def write_or_check(path, text: str, check: bool, regenerate: str) -> int:
    """Write a generated file, or (``check``) fail with how to ``regenerate`` it when it differs; exit code."""
    if check:
        if not path.is_file() or path.read_text() != text:
            print(f"{path} is out of date: run {regenerate}", file=sys.stderr)
            return 1
        return 0
    path.write_text(text)
    print(f"wrote {path}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if docs/INTERFACES.md is out of date")
    args = parser.parse_args(argv)
    return write_or_check(DOC, render(), args.check, "scripts/interfaces_doc")


if __name__ == "__main__":
    raise SystemExit(main())
