"""Every executable of the package, in one place: its console script, the settings class its parameters
come from, its params file, its place in the bring-up order, the demo's graph, and the topics it
publishes and subscribes to (without importing ROS: setup.py, the launch file, the bring-up, the study
and the docs read this). The
integration tests check each running node against what is written here, and docs/INTERFACES.md is
generated from it (``scripts/interfaces_doc``)."""

from __future__ import annotations

import dataclasses
import importlib
import re
from dataclasses import dataclass

# executable -> (module, settings class); each node declares exactly the parameters of its class.
EXECUTABLES = {
    "slope_layer": ("lrm_nav.core.stack", "SlopeLayerSettings"),
    "static_layer": ("lrm_nav.core.stack", "StaticLayerSettings"),
    "terrain_layer": ("lrm_nav.core.stack", "TerrainLayerSettings"),
    "dynamic_layer": ("lrm_nav.core.stack", "DynamicLayerSettings"),
    "risk_fusion": ("lrm_nav.core.stack", "RiskFusionSettings"),
    "mppi_controller": ("lrm_nav.core.stack", "MPPIControllerSettings"),
    "q500m_base": ("lrm_nav.core.stack", "Q500MBaseSettings"),
    "safety_monitor": ("lrm_nav.core.stack", "SafetyMonitorSettings"),
    "localizer": ("lrm_nav.core.stack", "LocalizerNodeSettings"),
    "field_sim": ("lrm_nav.sim.field", "FieldSimSettings"),
    "bag_replay": ("lrm_nav.io.bags", "BagReplaySettings"),
}


# The bring-up's own console script (lrm_nav.orchestration.bringup), beside one per node.
BRINGUP_SCRIPT = "lrm_nav_bringup = lrm_nav.orchestration.bringup:main"
# The dispatch console (lrm_nav.console): a web page and JSON API over the running stack, a DDS client of it
# (goals, /lrm/estop, /lrm/estop/reset; never a velocity), not a lifecycle node of the graph.
CONSOLE_SCRIPT = "lrm_console = lrm_nav.console.main:main"

# Bring-up order by role: the layers, then fusion, the monitor and the controller, the base (the chair
# moves last), a bag player after everything it feeds; an executable not named here comes last.
BRINGUP_ORDER = {"localizer": 0, "slope_layer": 0, "static_layer": 0, "terrain_layer": 0, "dynamic_layer": 0,
                 "risk_fusion": 1,
                 "safety_monitor": 2, "mppi_controller": 2, "q500m_base": 3, "field_sim": 3, "bag_replay": 4}

# The demo's node graph (scripts/demo, the launch file, the soak run): field_sim for the chair, the
# localiser, the four layers, fusion, the safety monitor and the controller.
DEMO_GRAPH = ("field_sim", "localizer", "slope_layer", "static_layer", "terrain_layer", "dynamic_layer",
              "risk_fusion", "safety_monitor", "mppi_controller")


def console_scripts() -> list:
    """setup.py's console scripts: ``<name> = lrm_nav.nodes.<name>:main`` for each, the bring-up and the
    console."""
    return [f"{name} = lrm_nav.nodes.{name}:main" for name in EXECUTABLES] + [BRINGUP_SCRIPT, CONSOLE_SCRIPT]


# Each executable's own params file in config/, where it is not ``<name>.yaml``.
OWN_FILES = {"q500m_base": "q500m.yaml"}


def params_file(executable: str) -> str:
    """The executable's own params file in config/ (the shared hardware files come after it)."""
    return OWN_FILES.get(executable, f"{executable}.yaml")


ENCLAVE_ROOT = "/lrm_nav"


def enclave(name: str) -> str:
    """The SROS2 enclave an executable runs as (config/sros2_policy.xml, scripts/sros2_keystore)."""
    return f"{ENCLAVE_ROOT}/{name}"


def settings_class(executable: str):
    module, name = EXECUTABLES[executable]
    return getattr(importlib.import_module(module), name)


# The QoS profiles the nodes use, by the names the tables below give them.
QOS = {
    "latched": "reliable, transient local, keep last 1 (like map_server: a late subscriber still gets the map)",
    "live": "reliable, volatile, keep last 5",
    "sensor_data": "best effort, volatile, keep last 5 (rclpy's qos_profile_sensor_data)",
    "images": "reliable, volatile, keep last 2: camera images as the RealSense and Orbbec drivers publish them",
    "image_qos": "the camera layers' parameter `image_qos`: `images` when reliable (the default), `sensor_data` "
                 "(best effort) for a best-effort source",
    "default": "reliable, volatile, keep last 10",
    "tf": "reliable, volatile, keep last 100 (tf2_ros's /tf)",
    "tf_static": "reliable, transient local, keep last 100 (tf2_ros's /tf_static: a late subscriber gets every "
                 "static transform)",
    "action_status": "reliable, transient local, keep last 1 (rclpy's action status)",
}


@dataclass(frozen=True)
class Topic:
    """A topic of an executable: ``<ns>`` stands for each camera namespace of its ``cameras``."""

    name: str
    type: str  # pkg/msg/Name
    qos: str  # a key of QOS
    direction: str  # "out" (publishes) or "in" (subscribes)
    meaning: str
    # (parameter, value) it depends on, or a tuple of such pairs (all must hold); value None: the parameter
    # is set (not empty). A ``<parameter>`` in the name is that parameter's value.
    when: tuple = ()

    def _replace_meaning(self, meaning: str) -> Topic:
        return dataclasses.replace(self, meaning=meaning)

    def _replace_when(self, when: tuple) -> Topic:
        return dataclasses.replace(self, when=when)

    def conditions(self) -> tuple:
        return () if not self.when else (self.when,) if isinstance(self.when[0], str) else self.when

    def applies(self, values: dict) -> bool:
        """Whether the node has this topic with its parameters ``values`` (flat names)."""
        return all(bool(values[name]) if value is None else values[name] == value
                   for name, value in self.conditions())

    def condition(self) -> str:
        return ", ".join(f"{name} set" if value is None else
                         f"{name}: {str(value).lower() if isinstance(value, bool) else value}"
                         for name, value in self.conditions())


@dataclass(frozen=True)
class Service:
    """A service an executable offers."""

    name: str
    type: str  # pkg/srv/Name
    meaning: str


SERVICES = {
    "safety_monitor": [Service("/lrm/estop/reset", "std_srvs/srv/Trigger",
                               "clears the latched emergency stop; refused while /lrm/estop is still true")],
    # An action is three services and two topics (its feedback and status are in TOPICS).
    "mppi_controller": [Service(f"/navigate_to_pose/_action/{part}", f"nav2_msgs/action/NavigateToPose_{kind}",
                                f"Nav2's navigate_to_pose action: {what}")
                        for part, kind, what in (("send_goal", "SendGoal", "a goal starts a mission"),
                                                 ("get_result", "GetResult", "reached, or aborted with the reason"),
                                                 ("cancel_goal", "CancelGoal", "cancel stops the chair"))],
}


def resolved(topic: Topic, values: dict) -> Topic:
    """``topic`` with a QoS that a parameter picks (``image_qos``) replaced by the profile it picks."""
    if topic.qos == "image_qos":
        return dataclasses.replace(topic, qos="images" if values["image_qos"] == "reliable" else "sensor_data")
    return topic


def topics_of(executable: str, values: dict) -> list[tuple[str, Topic]]:
    """(resolved name, topic) of every topic ``executable`` has with parameters ``values``: each camera
    namespace for ``<ns>``, the parameter's value for ``<parameter>`` (absolute names, as in the ROS graph);
    the bag's own topics left out."""
    out = []
    for topic in TOPICS[executable]:
        if not topic.applies(values) or topic.name.startswith("<every"):
            continue
        topic = resolved(topic, values)
        if topic.name.startswith("<ns>"):
            rest = re.sub(r"<(\w+)>", lambda m: str(values[m.group(1)]), topic.name[4:])
            out += [("/" + ns.strip("/") + rest, topic) for ns in values["cameras"]]
        elif topic.name.startswith("/<node>"):
            out.append((f"/{executable}" + topic.name[len("/<node>"):], topic))
        elif topic.name.startswith("<"):
            out.append((values[topic.name.strip("<>")], topic))
        else:
            out.append((topic.name, topic))
    return out


def _diagnostics() -> list[Topic]:
    """What every node publishes: its statuses, and (a managed node) its lifecycle transitions."""
    return [Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "default", "out",
                  "one status per input and output, on every change and at 1 Hz"),
            Topic("/<node>/transition_event", "lifecycle_msgs/msg/TransitionEvent", "default", "out",
                  "each lifecycle transition (rclpy.lifecycle)")]


_SAFETY_STATE_IN = Topic("/lrm/safety/state", "std_msgs/msg/String", "live", "in",
                         "safety_monitor's state: a protective stop (stop, drop, estop, stale, lost with scale 0) brakes "
                         "at emergency_decel")
_ESTOP_IN = Topic("/lrm/estop", "std_msgs/msg/Bool", "default", "in",
                  "true: stop now (safety_monitor latches it; the base brakes at emergency_decel while it is true)")
_ODOM_IN = Topic("/odom", "nav_msgs/msg/Odometry", "sensor_data", "in",
                 "the chair's velocity (its pose in odom_frame drifts: the layers place nothing by it)")
_POSE_IN = Topic("<pose_topic>", "geometry_msgs/msg/PoseWithCovarianceStamped", "sensor_data", "in",
                 "the chair's pose in world_frame (the localizer's, at the odometry's rate)")
_TF_IN = [Topic("/tf", "tf2_msgs/msg/TFMessage", "tf", "in", "transforms (the camera mounts a driver gives)"),
          Topic("/tf_static", "tf2_msgs/msg/TFMessage", "tf_static", "in",
                "static transforms: a camera mount a driver or a URDF gives replaces camera_rig.yaml's")]
_ODOM_TF_OUT = Topic("/tf", "tf2_msgs/msg/TFMessage", "tf", "out", "odom_frame -> base_link at odom_rate, as every "
                                                                 "ROS base gives it")
_CAMERA_IN = [
    Topic("<ns>/<depth_topic>", "sensor_msgs/msg/Image", "image_qos", "in",
          "depth aligned to colour: 16UC1 mm or 32FC1 m; 0, NaN, inf: no return", when=("image_transport", "raw")),
    Topic("<ns>/<depth_topic>/compressedDepth", "sensor_msgs/msg/CompressedImage", "image_qos", "in",
          "depth as image_transport's compressedDepth (16UC1 or 32FC1, PNG)", when=("image_transport", "compressed")),
    Topic("<ns>/color/camera_info", "sensor_msgs/msg/CameraInfo", "image_qos", "in", "the pinhole intrinsics"),
]

TOPICS = {
    "slope_layer": [
        Topic("/lrm/risk/slope", "nav_msgs/msg/OccupancyGrid", "latched", "out", "slope tiers over extent, once"),
        *_diagnostics()],
    "static_layer": [
        Topic("/lrm/risk/static", "nav_msgs/msg/OccupancyGrid", "latched", "out",
              "static obstacles and keep-outs over extent; again on each new cloud"),
        Topic("<cloud_topic>", "sensor_msgs/msg/PointCloud2", "default", "in",
              "a prior-map cloud in world_frame (reliable, keep last 1)", when=("cloud_topic", None)),
        *_diagnostics()],
    "terrain_layer": [
        *_CAMERA_IN,
        Topic("<ns>/segmentation/image_raw", "sensor_msgs/msg/Image", "image_qos", "in",
              "ADE20K class ids, mono8 or mono16", when=("label_source", "topic")),
        Topic("<ns>/color/image_raw", "sensor_msgs/msg/Image", "image_qos", "in", "colour, rgb8 or bgr8",
              when=(("label_source", "segformer"), ("image_transport", "raw"))),
        Topic("<ns>/color/image_raw/compressed", "sensor_msgs/msg/CompressedImage", "image_qos", "in",
              "colour as image_transport's compressed (JPEG or PNG)",
              when=(("label_source", "segformer"), ("image_transport", "compressed"))),
        _POSE_IN,
        Topic("/lrm/risk/terrain", "nav_msgs/msg/OccupancyGrid", "live", "out",
              "semantic traversability, the live window around the chair"),
        *_diagnostics()],
    "dynamic_layer": [
        *_CAMERA_IN, _POSE_IN, *_TF_IN,
        Topic("/lrm/risk/static", "nav_msgs/msg/OccupancyGrid", "latched", "in",
              "returns near its obstacles are not moving hazards"),
        Topic("/lrm/risk/dynamic", "nav_msgs/msg/OccupancyGrid", "live", "out",
              "moving hazards, the live window around the chair"),
        *_diagnostics()],
    "risk_fusion": [
        Topic("/lrm/risk/slope", "nav_msgs/msg/OccupancyGrid", "latched", "in", "the slope layer"),
        Topic("/lrm/risk/static", "nav_msgs/msg/OccupancyGrid", "latched", "in", "the static layer"),
        Topic("/lrm/risk/terrain", "nav_msgs/msg/OccupancyGrid", "live", "in", "the terrain layer"),
        Topic("/lrm/risk/dynamic", "nav_msgs/msg/OccupancyGrid", "live", "in", "the dynamic layer"),
        _POSE_IN,
        Topic("/lrm/risk/fused", "nav_msgs/msg/OccupancyGrid", "live", "out",
              "round(100 mu_fused) on the window around the chair; withheld while a layer is missing or stale"),
        *_diagnostics()],
    "mppi_controller": [
        Topic("/lrm/risk/fused", "nav_msgs/msg/OccupancyGrid", "live", "in", "the fused map MPPI plans over"),
        Topic("/lrm/risk/slope", "nav_msgs/msg/OccupancyGrid", "latched", "in", "for the global route"),
        Topic("/lrm/risk/static", "nav_msgs/msg/OccupancyGrid", "latched", "in", "for the global route"),
        _POSE_IN, _ODOM_IN,
        Topic("/goal_pose", "geometry_msgs/msg/PoseStamped", "default", "in", "the goal (RViz convention)"),
        Topic("/lrm/safety/state", "std_msgs/msg/String", "live", "in",
              "safety_monitor's state: a stall while it holds the chair is put down to it"),
        Topic("/cmd_vel_nav", "geometry_msgs/msg/Twist", "live", "out",
              "the planner's command to safety_monitor; zero when stopped", when=("use_stamped_cmd_vel", False)),
        Topic("/cmd_vel_nav", "geometry_msgs/msg/TwistStamped", "live", "out",
              "the planner's command to safety_monitor; zero when stopped", when=("use_stamped_cmd_vel", True)),
        Topic("/lrm/mppi/plan", "nav_msgs/msg/Path", "live", "out", "the optimal rollout"),
        Topic("/lrm/route", "nav_msgs/msg/Path", "live", "out", "the global route MPPI tracks"),
        Topic("/navigate_to_pose/_action/feedback", "nav2_msgs/action/NavigateToPose_FeedbackMessage", "default",
              "out", "the action's feedback: pose, distance and time remaining, time elapsed, recoveries"),
        Topic("/navigate_to_pose/_action/status", "action_msgs/msg/GoalStatusArray", "action_status", "out",
              "the action's goals and their states"),
        Topic("/lrm/mission/status", "std_msgs/msg/String", "live", "out",
              "JSON (core.mission.MissionStatus): mission, goal, state (active, stalled, reached, aborted), reason, "
              "recovery (while stalled, which recovery of the goal is under way: 1, 2, ...; else 0); on change and at 1 Hz"),
        *_diagnostics()],
    "q500m_base": [
        Topic("/cmd_vel", "geometry_msgs/msg/Twist", "live", "in",
              "commands, clamped to the envelope; obeyed only while every publisher is allowed",
              when=("use_stamped_cmd_vel", False)),
        Topic("/cmd_vel", "geometry_msgs/msg/TwistStamped", "live", "in",
              "commands, clamped to the envelope; obeyed only while every publisher is allowed",
              when=("use_stamped_cmd_vel", True)),
        _ESTOP_IN, _SAFETY_STATE_IN,
        Topic("/odom", "nav_msgs/msg/Odometry", "live", "out",
              "the chair's pose in odom_frame (the identity at its start) and speed at odom_rate",
              when=("backend", "fake")),
        Topic("/imu", "sensor_msgs/msg/Imu", "sensor_data", "out",
              "the fake chair's orientation on its ground (roll, pitch) at odom_rate", when=("backend", "fake")),
        _ODOM_TF_OUT._replace_when(("backend", "fake")),
        Topic("/luci/remote_joystick", "luci_messages/msg/LuciJoystick", "default", "out",
              "LUCI joystick commands", when=("backend", "luci")),
        *_diagnostics()],
    "safety_monitor": [
        Topic("/cmd_vel_nav", "geometry_msgs/msg/Twist", "live", "in",
              "the planner's command; passed on only while every publisher is allowed",
              when=("use_stamped_cmd_vel", False)),
        Topic("/cmd_vel_nav", "geometry_msgs/msg/TwistStamped", "live", "in",
              "the planner's command; passed on only while every publisher is allowed",
              when=("use_stamped_cmd_vel", True)),
        *[t._replace_meaning(t.meaning + "; back-projected by the monitor itself (no grid)")
          if t.name.startswith("<ns>/<depth_topic>") else t for t in _CAMERA_IN],
        Topic("/odom", "nav_msgs/msg/Odometry", "sensor_data", "in",
              "speed, and the motion that carries the points between frames (odom_frame)"),
        _POSE_IN._replace_meaning("the localiser's pose: its covariance for the lost rule"),
        _ESTOP_IN,
        Topic("<imu_topic>", "sensor_msgs/msg/Imu", "sensor_data", "in", "roll and pitch for the tilt rule",
              when=("imu_topic", None)),
        Topic("/cmd_vel", "geometry_msgs/msg/Twist", "live", "out", "the command the base may execute",
              when=("use_stamped_cmd_vel", False)),
        Topic("/cmd_vel", "geometry_msgs/msg/TwistStamped", "live", "out", "the command the base may execute",
              when=("use_stamped_cmd_vel", True)),
        Topic("/lrm/safety/state", "std_msgs/msg/String", "live", "out",
              "JSON: state (clear, slowdown, approach, tilt, stop, drop, lost, stale, estop), nearest_m, scale, reason; "
              "on change and at 1 Hz"),
        Topic("/lrm/safety/zones", "visualization_msgs/msg/MarkerArray", "live", "out",
              "the stop and slowdown outlines round the chair, in world_frame, at 1 Hz, for RViz"),
        *_TF_IN,
        Topic("/tf_static", "tf2_msgs/msg/TFMessage", "tf_static", "out",
              "camera_rig.yaml's mounts (base_link -> each camera's optical frame, as its camera_info names it) "
              "for the cameras no driver or URDF places", when=("publish_rig_tf", True)),
        *_diagnostics()],
    "field_sim": [
        Topic("/cmd_vel", "geometry_msgs/msg/Twist", "live", "in",
              "commands to the simulated chair; obeyed only while every publisher is allowed"),
        _ESTOP_IN, _SAFETY_STATE_IN,
        Topic("/odom", "nav_msgs/msg/Odometry", "live", "out",
              "the simulated chair's odometry at odom_rate, in odom_frame, drifting as a real chair's does"),
        _ODOM_TF_OUT,
        Topic("/lrm/sim/truth", "geometry_msgs/msg/PoseStamped", "live", "out",
              "ground truth: the chair's true pose in world_frame, for the metrics (no node of the stack reads it)"),
        Topic("/imu", "sensor_msgs/msg/Imu", "sensor_data", "out",
              "the simulated chair's orientation on its ground (roll, pitch) at odom_rate"),
        Topic("<ns>/color/image_raw", "sensor_msgs/msg/Image", "images", "out", "rgb8"),
        Topic("<ns>/depth/image_raw", "sensor_msgs/msg/Image", "images", "out", "16UC1 millimetres"),
        Topic("<ns>/segmentation/image_raw", "sensor_msgs/msg/Image", "images", "out", "mono8 ADE20K ids"),
        Topic("<ns>/color/camera_info", "sensor_msgs/msg/CameraInfo", "images", "out", "intrinsics"),
        Topic("<ns>/color/image_raw/compressed", "sensor_msgs/msg/CompressedImage", "images", "out",
              "image_transport's compressed colour (JPEG), encoded only while subscribed"),
        Topic("<ns>/depth/image_raw/compressedDepth", "sensor_msgs/msg/CompressedImage", "images", "out",
              "image_transport's compressedDepth (16UC1, PNG), encoded only while subscribed"),
        Topic("/lrm/sim/people", "geometry_msgs/msg/PoseArray", "live", "out", "ground truth: the people"),
        Topic("/lrm/sim/contacts", "std_msgs/msg/Int32", "live", "out", "ground truth: contact events so far"),
        Topic("/lrm/sim/contacts_by", "std_msgs/msg/Int32MultiArray", "live", "out",
              "ground truth: contact events so far with a structure, of the chair moving into a person, and of "
              "a person walking into the chair (stopped or slower), and drop-offs (a wheel or caster over a "
              "drop-off's edge); the dimension's label names them in that order"),
        Topic("/lrm/sim/clearance", "std_msgs/msg/Float32", "live", "out",
              "ground truth: least distance from the chair's outline to a wall or person (m)"),
        *_diagnostics()],
    "localizer": [
        *[dataclasses.replace(t, when=t.conditions() + (("registration", True),)) for t in _CAMERA_IN],
        Topic("/odom", "nav_msgs/msg/Odometry", "sensor_data", "in", "the odometry the pose rides on (odom_frame)"),
        Topic("/initialpose", "geometry_msgs/msg/PoseWithCovarianceStamped", "default", "in",
              "RViz's 2D Pose Estimate: where the chair is (as AMCL takes it)"),
        Topic("<cloud_topic>", "sensor_msgs/msg/PointCloud2", "default", "in",
              "a prior-map cloud in world_frame (reliable, keep last 1)", when=("cloud_topic", None)),
        Topic("<external_pose_topic>", "geometry_msgs/msg/PoseWithCovarianceStamped", "default", "in",
              "another localiser's pose (amcl_pose, localization_pose): the correction at its stamp",
              when=("external_pose_topic", None)),
        Topic("<pose_topic>", "geometry_msgs/msg/PoseWithCovarianceStamped", "live", "out",
              "the chair's pose in world_frame at the odometry's rate; the covariance grows with the distance "
              "since the last good registration"),
        Topic("/tf", "tf2_msgs/msg/TFMessage", "tf", "out", "world_frame -> odom_frame at the odometry's rate, as "
                                                           "AMCL and RTAB-Map give it"),
        *[dataclasses.replace(t, when=(("registration", True),)) for t in _TF_IN],
        *_diagnostics()],
    "bag_replay": [
        Topic("<every topic of the bag>", "<its type>", "default", "out", "the bag's messages at their timing"),
        Topic("/clock", "rosgraph_msgs/msg/Clock", "default", "out", "the bag's time", when=("clock", True)),
        *_diagnostics()],
}
