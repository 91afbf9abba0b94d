"""The parameter table's groups of the command-line tools, which belong to no node: the
launcher (`idiotypic launch`), the topic tools and `idiotypic anatomy`. params/table.py holds
them in GROUPS with every other group and re-exports them."""

from __future__ import annotations

from idiotypic_robot.params.entries import INF, _d, _i, _non_negative, _positive
from idiotypic_robot.params.group import Entry, Group

LAUNCH_SECTION = "idiotypic_launch"  # graph.yaml: the launcher's own settings (no node's)
ANATOMY_SECTION = "idiotypic_anatomy"  # anatomy.yaml: `idiotypic anatomy`'s settings (no node's)
TOPIC_SECTION = "idiotypic_topic"  # graph.yaml: the topic tools' discovery settings
MAX_DOMAIN_ID = 232  # the largest ROS_DOMAIN_ID (Fast DDS ports stay below 65536)

# `idiotypic launch` itself (nodes/isolation.py): one graph per ROS_DOMAIN_ID.
LAUNCH = Group("graph.yaml", LAUNCH_SECTION, (), (
    _positive("isolation_window", "wall s of discovery before the launcher decides its domain "
              "holds no other graph"),
    _positive("guard_period", "wall s between looks for foreign publishers during a run"),
    Entry("auto_domains", "int[]", "--domain-id auto: [low, high], the first free id in it",
          (0, MAX_DOMAIN_ID)),
    _positive("progress_every", "simulated s between the launcher's progress lines when "
              "stderr is not a terminal (on a terminal one line is updated in place)"),
))

# `idiotypic topic list|info|hz`: discovery has settled once the graph stayed unchanged this
# long (more than Fast DDS's 3 s announcement period), waiting at most --spin-time.
TOPIC_TOOLS = Group("graph.yaml", TOPIC_SECTION, (), (
    _positive("settle_time", "wall s the graph must stay unchanged before the topic tools "
              "answer"),
    _positive("spin_time", "default --spin-time: wall s the topic tools wait at most for "
              "discovery to settle"),
    _positive("daemon_idle_timeout", "wall s without a call after which the graph daemon of "
              "a domain exits (`idiotypic daemon`)"),
    _non_negative("daemon_quiet", "wall s the daemon's graph must have stayed unchanged, and "
                  "since the request came, before it answers (a node that just started or "
                  "stopped is seen whole)"),
))

# `idiotypic anatomy` (experiments/anatomy.py): what counts as stuck and as a repeated cycle.
ANATOMY = Group("anatomy.yaml", ANATOMY_SECTION, (), (
    _positive("stuck_distance", "m: a window of stuck_periods periods in which the robot never "
              "got farther than this from where the window began is stuck"),
    _i("stuck_periods", "arbitration periods in one stuck window", 1, 1_000_000),
    _i("cycle_max_period", "longest pattern of winners (in periods) searched for repeats",
       1, 100),
    _i("cycle_min_repeats", "times in a row a pattern of winners must repeat to be a cycle",
       2, 1_000_000),
    _i("table_rows", "rows of each list in the text table (the JSON has every row)",
       1, 1_000_000),
    # Traps (experiments/anatomy_traps.py): wedged windows, loops, wandering rooms.
    _i("wedged_periods", "periods in a row with every tick's move refused: a wedged window", 1),
    _i("loop_periods", "periods in a row a loop lasts at least", 2),
    _i("loop_min_antibodies", "fewest antibodies a loop cycles between", 1),
    _i("loop_max_antibodies", "most antibodies a loop cycles between", 1),
    _i("loop_min_turns", "separate stretches each antibody of a loop wins at least", 1),
    _non_negative("loop_progress_tolerance", "m: a loop's route_left falls by at most this"),
    _d("wander_factor", "a room is wandering when its time exceeds this times the median "
       "time of the rooms the run entered", 1.0, INF, "()"),
))
