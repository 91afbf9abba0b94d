"""Every parameter of the project, declared once: type, range or choices, what it means.

Defaults live only in the params files of config/params/ (one group of this table per file
section); this table says what each value may be. The core dataclasses (NetworkParams,
RewardParams, Thresholds, LoopTiming, SimParams), the nodes' declarations, the CLI's argparse
checkers and the experiment-protocol checker all take their specs from here, so they accept
and refuse the same values.
"""

from __future__ import annotations

from typing import Any

from idiotypic_robot.params.entries import _d, _i, _non_negative, _positive, _s
from idiotypic_robot.params.files import ALL_NODES
from idiotypic_robot.params.group import Entry, Group, project_values
from idiotypic_robot.params.spec import ParamSpec
from idiotypic_robot.params.tool_table import (  # noqa: F401 - part of this table
    ANATOMY,
    ANATOMY_SECTION,
    LAUNCH,
    LAUNCH_SECTION,
    MAX_DOMAIN_ID,
    TOPIC_SECTION,
    TOPIC_TOOLS,
)

SEED_MAX = 2**31 - 1
# Seeds of every random stream (simulator noise, eq. 10 paratopes, protocol runs): the
# non-negative 32-bit integers, the range sim_node's `seed` parameter declares.
SEED_RANGE = (0, SEED_MAX)
SYSTEMS = ("S1", "S2", "S3")  # S1 RL only, S2 simplified network, S3 full network
LEARNING_SCHEMES = ("strong", "weak")  # SPEC section 6
# SPEC section 5, every T1 = 0: the lowest index, a seeded uniform choice, or stage 1 over the
# other presenting antigens alone (uniform if that is all zeros too): core.network.
ZERO_MATCH_READINGS = ("lowest", "uniform", "others")
# The idiotope: Table IV's fixed matrix (the paper), or the variable one of VII-B (S4).
IDIOTOPE_MODES = ("fixed", "variable")
SIM_NODE, ANTIGEN_NODE, ARBITER_NODE, RECORDER_NODE, FOXGLOVE_NODE = (
    "sim_node", "antigen_node", "arbiter_node", "recorder_node", "foxglove_node")
GRAPH_NODES = (SIM_NODE, ANTIGEN_NODE, ARBITER_NODE)
STALE_OFF = 0.0  # arbiter_node's stale_periods: never stop the robot for stale /antigens
N_REAR_SONARS = 8  # the P3DX rear sonar ring (SPEC section 7), indices 0-7; sim.yaml lists 8
# sim_node's `sensor_rate`: the sensor topics every control tick, or (lockstep only) only on
# the arbitration and learning ticks the antigen node needs; /clock and /odom every tick.
SENSOR_EVERY_TICK, SENSOR_AT_DECISIONS = "tick", "decision"
SENSOR_RATES = (SENSOR_EVERY_TICK, SENSOR_AT_DECISIONS)
# recorder_node's `log_time` (nodes/recorder_node.py).
LOG_TIMES = ("receive", "publication")
# Parameters rclpy declares itself on every node, and prefixes of ones it manages: a params
# file or -p may set them without a node declaring them.
ROS_BUILTIN_PARAMS = ("use_sim_time", "start_type_description_service")
ROS_BUILTIN_PREFIXES = ("qos_overrides.",)
# How the robot meets the world (sim.yaml `contact_model`).
# stage-2.0.1: on Stage's occupancy raster (sim/contacts/raster.py); stage-2.0.1-exact: the same
# position model testing the exact polygons. Built by sim/contacts (make_contacts).
CONTACT_MODELS = ("stage-2.0.1", "stage-2.0.1-exact", "stage", "physics")
# The dominant-3/7 rule's "faster antibodies": the speed the odometry measured between the two
# readings, or the antibody's own signed speed of Table II (learning.yaml `speed_reading`).
SPEED_READINGS = ("measured", "antibody")
# The blob finder (sim.yaml `camera_model`): a pinhole camera counting the pixels of each
# marker face, or Stage 2.0.1's column blob finder (heights for a fixed-size object).
CAMERA_MODELS = ("pinhole", "stage")
# What stands in for the real-time running of the paper's Player clients (sim.yaml
# `realtime_standin`): nothing (every command runs exactly, on time); a random delay of each new
# command (jitter); that and sensors read a random number of ticks late (timing); or actuation
# noise on every tick (actuation: it perturbs the commands themselves, so it belongs to the
# aria-p3dx profile, not to Stage, which executes every command exactly).
REALTIME_STANDINS = ("none", "jitter", "timing", "actuation")


# --------------------------------------------------------------------------------------------
# The table
# --------------------------------------------------------------------------------------------

NETWORK = Group("network.yaml", ARBITER_NODE, (ARBITER_NODE,), (
    _s("system", "S1 (RL only), S2 (simplified network), S3 (full)", SYSTEMS),
    _s("learning", "reinforcement scheme (SPEC section 6)", LEARNING_SCHEMES),
    _d("k1", "suppression weight (eq. 6)", 0.0, 1.0),
    _positive("b", "concentration rate constant (eq. 8), > 0"),
    # Eq. 8: a death rate, kept low compared to b; k2 = 1 would forget every concentration
    # at each step (and k2 > 1 make them negative before the floor).
    _d("k2", "death rate (eq. 8)", 0.0, 1.0, "[)"),
    _s("idiotope", "fixed = Table IV (config/idiotope.csv or idiotope_file); variable = "
       "random start developed by negative scores (paper VII-B; S2/S3 only)", IDIOTOPE_MODES),
    _s("zero_match", "every T1 = 0: lowest = antibody 0; uniform = a uniform draw (stream of "
       "the run seed); others = stage 1 over the other presenting antigens, else uniform",
       ZERO_MATCH_READINGS),
))

# The variable idiotope's rates (core/idiotope.py; config/params/idiotope.yaml quotes VII-B).
IDIOTOPE = Group("idiotope.yaml", ARBITER_NODE, (ARBITER_NODE,), (
    _d("idiotope_increment", "variable idiotope: fraction of the distance to 1 an element "
       "closes after a negative score", 0.0, 1.0),
    _d("idiotope_decay", "variable idiotope: fraction of itself an element loses after a "
       "score >= 0", 0.0, 1.0, "[)"),
))

_REWARD = "reward scale (config/params/learning.yaml)"
LEARNING = Group("learning.yaml", ARBITER_NODE, (ARBITER_NODE,), (
    _non_negative("obstacle_gain", _REWARD),
    _positive("sector_change_divisor", _REWARD),
    _non_negative("obstacle_reverse_penalty", _REWARD),
    _non_negative("enclosed_gain", _REWARD),
    _non_negative("enclosed_reverse_penalty", _REWARD),
    _non_negative("global_gain", _REWARD),
    _non_negative("move_gain", _REWARD),
    _non_negative("move_threshold", _REWARD),
    _non_negative("no_move_penalty", _REWARD),
    _d("fast_speed", f"{_REWARD}: measured speed ratio of M at or above which an action is "
       "fast", 0.0, 1.0, "(]"),
    _non_negative("fast_reward", _REWARD),
    # "Slower antibodies receive a small penalty": a fraction (< 1) of the smallest fast reward.
    _d("slow_penalty_fraction", f"{_REWARD}: fraction of the smallest fast reward", 0.0, 1.0,
       "[)"),
    _non_negative("in_sight_reward", _REWARD),
    _non_negative("straight_reward", _REWARD),
    _d("centre_fraction", f"{_REWARD}: of the image width", 0.0, 0.5),
    _non_negative("lost_penalty", _REWARD),
    _non_negative("close_distance", _REWARD),
    _non_negative("negative_speed_gain", _REWARD),
    _s("speed_reading", "dominant 3/7: what 'faster antibodies' judges - measured = the "
       "odometry speed between the readings, antibody = the antibody's signed Table II speed",
       SPEED_READINGS),
))

THRESHOLDS = Group("antigens.yaml", ANTIGEN_NODE, (ANTIGEN_NODE,), (
    _d("object_distance", "m, a laser minimum below this presents an obstacle antigen (0-2)",
       0.0, 100.0),
    _d("average_threshold",
       "m, mean laser reading at or above: open space (3), else enclosed (4)", 0.0, 100.0),
    _d("rear_distance",
       "m, mean rear sonar reading below this presents 'blocked behind' (6)", 0.0, 100.0),
    _i("marker_min_area", "px, smallest marker blob that presents 'door marker seen' (7)",
       0, 1_000_000),
    Entry("rear_sonars", "int[]", "rear sonars (distinct indices) the 'blocked behind' (6) "
          "mean is taken over", (0, N_REAR_SONARS - 1)),
))

CONTROL = Group("control.yaml", ALL_NODES, GRAPH_NODES, (
    _d("control_rate", "Hz, control ticks per simulated second", 0.1, 1000.0),
    _i("arbitration_every", "ticks between arbitration points", 2, 100000),
    _i("learning_offset", "ticks after an arbitration point at which its action is scored",
       1, 99999),
    # Every node declares `timeout` so control.yaml can be handed to all; sim_node uses it.
    _positive("timeout", "simulated s before a run ends unfinished (sim_node)"),
))

CLOCK = Group("graph.yaml", ALL_NODES, GRAPH_NODES, (
    _d("clock_offset", "s of ROS time at simulated time 0 (the sim never publishes time 0)",
       0.001, 1e6),
))

SIM_GRAPH = Group("graph.yaml", SIM_NODE, (SIM_NODE,), (
    _s("world", "world file"),
    _i("seed", "simulator noise seed", *SEED_RANGE),
    Entry("lockstep", "bool", "wait for /arbiter/state at every arbitration point (a learning "
          "point's: at the run's end)"),
    _d("real_time_factor", "simulated s per wall s; 0 = as fast as possible", 0.0, 1e6),
    _d("cmd_timeout", "simulated s after which a /cmd_vel is stale and replaced by zero",
       0.0, 1e6),
    _d("sync_timeout", "wall s to wait for the arbiter in lockstep; then the run ends with an "
       "error naming the silent node", 0.01, 1e6),
    _d("start_timeout",
       "wall s to wait for subscribers (and, in lockstep, the arbiter) before tick 0", 0.0, 1e6),
    _d("start_settle", "wall s the start conditions must hold before tick 0: discovery is not "
       "symmetric in time, so the other nodes' writers may match their readers a moment later "
       "(idiotypic launch passes 0: each writer's own matches gate the start instead)",
       0.0, 60.0),
    _s("start_subscribers", "comma-separated TOPIC:N, e.g. '/odom:2': tick 0 also waits until "
       "TOPIC has N subscribers (a monitor that must see the whole run)"),
    _s("ready_topic", "comma-separated latched std_msgs/Bool topics: tick 0 also waits for a "
       "true on each, e.g. from a monitor once it is connected; '' = none"),
    _s("pace_topics", "lockstep: comma-separated progress topics (rosgraph_msgs/Clock) of "
       "readers that must see every message (a recorder, a bridge); the sim waits for the "
       "slowest rather than run more than pace_window ahead of it; '' = none"),
    _d("pace_window", "simulated s a paced reader may fall behind the sim (well under its "
       "keep-last depth in ticks)", 0.1, 1e6),
    _s("sim_params_file", "simulator params file; '' = config/params/sim.yaml"),
    _s("arbiter_id", "accept /arbiter/state only from the arbiter of this id; '' = the first "
       "that answers"),
    _s("sensor_rate", "tick = the sensor topics every control tick; decision = (lockstep "
       "only) only at arbitration and learning ticks, /clock and /odom every tick",
       SENSOR_RATES),
))

# A decision writer's start gate (antigen_node, arbiter_node; idiotypic launch sets them).
WRITER_GATE = (
    _s("start_subscribers", "comma-separated TOPIC:N of this node's own topics: once each "
       "writer has matched N readers, `ready_output` says true (a reader a writer has not "
       "matched would miss its messages)"),
    _s("ready_output", "latched std_msgs/Bool topic saying true once start_subscribers hold "
       "(the sim's ready_topic waits for it); '' = none"),
)

ANTIGEN_GRAPH = Group("graph.yaml", ANTIGEN_NODE, (ANTIGEN_NODE,), (
    _i("max_pending", "incomplete ticks kept while waiting for their last message", 1, 100000),
    *WRITER_GATE,
))

ARBITER_GRAPH = Group("graph.yaml", ARBITER_NODE, (ARBITER_NODE,), (
    _s("paratope_file", "starting 16 x 8 paratope CSV"),
    _s("idiotope_file", "idiotope CSV; '' = config/idiotope.csv (fixed) or a random start "
       "(variable)"),
    _i("seed", "run seed; a variable idiotope's random start is drawn from a stream of its own "
       "derived from it (idiotypic launch passes sim_node's seed)", *SEED_RANGE),
    _s("save_paratope_to",
       "write the final paratope here at shutdown and when the run ends; '' = no"),
    _d("stale_periods",
       "stop the robot when /antigens is older than this many arbitration periods; 0 = never "
       "(a lockstep launch: the sim watches /antigens there)", STALE_OFF, 1e6),
    _s("arbiter_id", "identity sent in /arbiter/state; '' = node name, pid and a random token"),
    *WRITER_GATE,
))

_SIM = "simulator parameter, sim.yaml"
SIM = Group("sim.yaml", SIM_NODE, (SIM_NODE,), (
    _i("substeps", f"{_SIM}: motion substeps per control tick", 1),
    _s("contact_model", f"{_SIM}: stage-2.0.1 moves as Stage 2.0.1's position model (Euler "
       "step, a colliding move redone in fifths, unclamped commands) on Stage's occupancy "
       "raster, which the laser and sonars also trace; stage-2.0.1-exact the same against the "
       "exact polygons; stage refuses a ramped substep that would overlap anything solid; "
       "physics lets pymunk's solver push back", CONTACT_MODELS),
    _i("creep_max_steps", f"{_SIM}: stage-2.0.1: most fifth-steps a refused move creeps "
       "(Stage's loop has no limit; a cap keeps a raster artefact from hanging a run)", 1,
       1_000_000),
    _positive("robot_length", f"{_SIM}: m, footprint length (bounding box)"),
    _positive("robot_width", f"{_SIM}: m, footprint width (bounding box)"),
    Entry("footprint_x", "double[]", f"{_SIM}: m, body polygon x (forward) about the rotation "
          "centre (a convex polygon, at least 3 points)"),
    Entry("footprint_y", "double[]", f"{_SIM}: m, body polygon y (left), as footprint_x"),
    _positive("robot_mass", f"{_SIM}: kg"),
    _positive("max_linear_speed", f"{_SIM}: m/s, commands are clipped to this"),
    _positive("max_angular_speed", f"{_SIM}: rad/s"),
    _positive("max_linear_accel", f"{_SIM}: m/s^2, wheel speed ramp"),
    _positive("max_angular_accel", f"{_SIM}: rad/s^2"),
    _positive("stop_linear_decel", f"{_SIM}: m/s^2, braking of a commanded stop"),
    _positive("stop_angular_decel", f"{_SIM}: rad/s^2, braking of a commanded stop"),
    _non_negative("motion_noise_std", f"{_SIM}: relative actuation noise on speed"),
    _non_negative("turn_noise_std", f"{_SIM}: rad/s actuation noise on yaw rate"),
    _non_negative("wall_friction", f"{_SIM}: Coulomb friction robot/wall"),
    _d("stall_fraction", f"{_SIM}: achieved / commanded motion below this stalls", 0.0, 1.0,
       "(]"),
    _non_negative("stall_min_speed", f"{_SIM}: m/s, slower commands count as not moving"),
    _non_negative("stall_min_rate", f"{_SIM}: rad/s, slower turns count as not turning"),
    _i("laser_beams", f"{_SIM}: beams of the front laser", 1),
    _positive("laser_fov_deg", f"{_SIM}: deg, laser field of view"),
    _positive("laser_range_max", f"{_SIM}: m"),
    _non_negative("laser_range_min", f"{_SIM}: m"),
    _non_negative("laser_noise_std", f"{_SIM}: m, Gaussian noise on each return"),
    _d("laser_x", f"{_SIM}: m ahead of the robot centre"),
    Entry("sonar_x", "double[]", f"{_SIM}: m, rear sonar positions (x)"),
    Entry("sonar_y", "double[]", f"{_SIM}: m, rear sonar positions (y)"),
    Entry("sonar_heading_deg", "double[]", f"{_SIM}: deg, rear sonar headings"),
    _positive("sonar_range_max", f"{_SIM}: m"),
    _non_negative("sonar_cone_deg", f"{_SIM}: deg, full cone width"),
    _i("sonar_rays", f"{_SIM}: rays per sonar cone", 1),
    _non_negative("sonar_noise_std", f"{_SIM}: m"),
    _positive("camera_fov_deg", f"{_SIM}: deg, horizontal"),
    _i("camera_width", f"{_SIM}: px", 1),
    _i("camera_height_px", f"{_SIM}: px", 1),
    _d("camera_x", f"{_SIM}: m ahead of the robot centre"),
    _d("camera_z", f"{_SIM}: m above the floor"),
    _positive("camera_range_max", f"{_SIM}: m, markers further away are not reported"),
    _i("blob_min_area", f"{_SIM}: px, smaller blobs are not reported", 0),
    _s("camera_model", f"{_SIM}: pinhole counts each marker face's pixels; stage is Stage "
       "2.0.1's column blob finder", CAMERA_MODELS),
    _positive("blob_object_height", f"{_SIM}: m, camera_model stage: the fixed object height "
              "every blob's rows are drawn for"),
    _s("realtime_standin", f"{_SIM}: what stands in for real-time running: none; jitter (each "
       "new command starts 0..command_jitter_ticks ticks late, the previous one running on); "
       "timing (jitter, and each tick's readings are those of 0..sensor_lag_ticks ticks "
       "earlier); actuation noise (motion/turn_noise_std, aria-p3dx)", REALTIME_STANDINS),
    _i("command_jitter_ticks", f"{_SIM}: realtime_standin jitter or timing: largest delay "
       "(ticks) of a new command", 0, 1000),
    _i("sensor_lag_ticks", f"{_SIM}: realtime_standin timing: largest age (ticks) of the "
       "readings a tick's sensors give", 0, 1000),
    _i("marker_samples", f"{_SIM}: points across a marker tested for occlusion", 1),
    _positive("plan_resolution", f"{_SIM}: m, grid of the solvability check"),
    Entry("colors", "string", "world colour name '{key}' (#RRGGBB)", nested=True),
))

RECORDER = Group("recorder.yaml", RECORDER_NODE, (RECORDER_NODE,), (
    _s("output", "MCAP file to write; empty = bags/run-<time>.mcap"),
    Entry("overwrite", "bool", "replace an existing output file"),
    Entry("all_topics", "bool", "record every topic on the graph"),
    Entry("topics", "string[]", "topics to record (also when all_topics is false)"),
    Entry("exclude", "string[]", "topics never recorded"),
    Entry("include_hidden", "bool", "also record hidden topics"),
    _d("discovery_period", "s of wall time between topic discovery", 0.05, 60.0),
    _i("qos_depth", "keep-last depth (message cache) per subscription", 1, 1_000_000),
    _i("chunk_size", "bytes of messages per zstd chunk (write cache)", 1024, 1 << 30),
    _d("flush_period",
       "s of wall time between chunk flushes; bounds the data a SIGKILL loses", 0.01, 60.0),
    _i("min_free_mb", "MiB that must be free on the output disk at start", 0, 1 << 30),
    _d("drain_time", "s spent taking queued messages at shutdown", 0.0, 10.0),
    Entry("tf_from_odom", "bool", "write /tf from odometry and /tf_static"),
    _s("odom_topic", "odometry topic for odom -> base_link"),
    _s("base_frame", "parent of the sensor frames"),
    _s("laser_frame", "frame of /scan"),
    _s("camera_frame", "frame of /blobs"),
    _s("sonar_frame_prefix", "sonar frames prefix + 0..7"),
    _d("laser_z", "m, laser height in base_link", -5.0, 5.0),
    _d("sonar_z", "m, sonar height in base_link", -5.0, 5.0),
    _s("sim_params_file",
       "sim params file with the sensor poses; empty = config/params/sim.yaml"),
    Entry("wait_topics", "string[]", "topics that must be recorded (subscribed, matched) "
          "before `ready_output` says true"),
    _s("ready_input", "latched Bool topic that must say true before `ready_output` does; "
       "'' = none"),
    _s("ready_output", "latched Bool topic: true once the recorder is ready (see wait_topics); "
       "'' = none"),
    _d("ready_settle", "wall s every wait topic must have stayed matched before ready (writers "
       "match readers slightly later)", 0.0, 60.0),
    _s("progress_topic", "latched rosgraph_msgs/Clock topic: the /clock time taken so far, for "
       "a lockstep sim that paces itself on it (its pace_topics); '' = none"),
    _d("progress_period", "simulated s between progress messages (under the sim's "
       "pace_window)", 0.01, 1e6),
    _s("run_metadata", "JSON object of strings describing the run (world, seed, system, ...), "
       "stored in the bag's metadata"),
    _s("log_time", "each message's log time: receive = the node clock on arrival (ros2 bag "
       "record); publication = when it was published (with use_sim_time: the simulated time "
       "then, from /clock)", LOG_TIMES),
))

FOXGLOVE = Group("foxglove.yaml", FOXGLOVE_NODE, (FOXGLOVE_NODE,), (
    _i("port", "TCP port of the WebSocket server (0 = any free)", 0, 65535),
    _s("host", "address the server binds"),
    _s("server_name", "name shown in Foxglove"),
    _i("message_backlog", "messages queued per client; a slow client loses the oldest",
       1, 1 << 20),
    _i("niceness", "added to the process's nice value (lower CPU priority than the graph's "
       "nodes)", 0, 19),
    _d("close_linger", "wall s the server stays up at shutdown so clients get what is queued",
       0.0, 60.0),
    _s("time_topic", "rosgraph_msgs/Clock topic whose time the server announces; '' = none"),
    _s("trail_topic", "derived channel with the robot's path (Marker segments); '' = none"),
    _d("trail_min_step", "m moved before the next trail segment", 0.0, 100.0),
    _d("trail_width", "m, trail line width", 1e-4, 10.0),
    Entry("trail_color", "double[]", "trail r, g, b, a", (0.0, 1.0)),
    _s("winner_topic", "derived JSON channel with the winner's T1 and Tg; '' = none"),
    _s("arbiter_topic", "ArbiterState topic the winner channel reads"),
))

GROUPS = (NETWORK, IDIOTOPE, LEARNING, THRESHOLDS, CONTROL, CLOCK, SIM_GRAPH, ANTIGEN_GRAPH,
          ARBITER_GRAPH, LAUNCH, TOPIC_TOOLS, ANATOMY, SIM, RECORDER, FOXGLOVE)

NODE_GROUPS: dict[str, tuple[Group, ...]] = {
    SIM_NODE: (SIM_GRAPH, CONTROL, CLOCK, SIM),
    ANTIGEN_NODE: (THRESHOLDS, CONTROL, CLOCK, ANTIGEN_GRAPH),
    ARBITER_NODE: (NETWORK, IDIOTOPE, LEARNING, CONTROL, CLOCK, ARBITER_GRAPH),
    RECORDER_NODE: (RECORDER,),
    FOXGLOVE_NODE: (FOXGLOVE,),  # + the recorder parameters it shares (foxglove_node.SHARED)
}


def group_of(name: str, node: str | None = None) -> Group:
    """The group declaring parameter `name` (of `node`, when two nodes share a name)."""
    for g in GROUPS:
        if name in g.names and (node is None or node in g.nodes):
            return g
    raise KeyError(f"no parameter {name!r}" + (f" of {node}" if node else ""))


def entry(name: str, node: str | None = None) -> Entry:
    """The table entry of `name` (type, range, choices; no default)."""
    return group_of(name, node).entry(name)


def spec(name: str, node: str | None = None) -> ParamSpec:
    """The spec of `name`, with the project's default."""
    g = group_of(name, node)
    return g.entry(name).spec(project_values(g)[name])


def default(name: str, node: str | None = None) -> Any:
    """The project's value of `name` (from its params file)."""
    return project_values(group_of(name, node))[name]


def node_specs(node: str) -> list[ParamSpec]:
    """Every parameter `node` declares, in declaration order, with the project's defaults."""
    return [s for g in NODE_GROUPS[node] for s in g.specs()]
