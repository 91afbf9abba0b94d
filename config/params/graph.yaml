# The node graph's own parameters (ROS 2 params file for sim_node, antigen_node, arbiter_node).
# The physics, thresholds, network and reward values live in sim.yaml, antigens.yaml,
# network.yaml and learning.yaml; the loop timing in control.yaml. `idiotypic run` reads those
# same files, so the graph and the headless loop agree.
/**:
  ros__parameters:
    clock_offset: 1.0          # s of ROS time at simulated time 0 (the sim never publishes time 0)
sim_node:
  ros__parameters:
    world: worlds/maze.yaml    # world file (relative: cwd, then the package share dir)
    seed: 0                    # simulator noise seed
    lockstep: false            # wait for the arbiter at every arbitration point (and the last learning point)
    sensor_rate: tick          # tick = sensors every tick; decision = (lockstep) only at arbitration/learning ticks
    real_time_factor: 1.0      # 1.0 = real time, 2.0 = twice as fast, 0 = as fast as possible
    cmd_timeout: 0.15          # simulated s: a /cmd_vel older than this is replaced by zero (1.5 ticks)
    sync_timeout: 10.0         # wall s to wait for the arbiter in lockstep; then the run ends with an error
    start_timeout: 30.0        # wall s to wait for the graph's subscribers before tick 0
    start_settle: 0.5          # wall s the start conditions must hold before tick 0 (launch: 0, each writer's own matches are its gate)
    start_subscribers: ""      # also wait for TOPIC:N subscribers before tick 0 (comma-separated)
    ready_topic: ""            # also wait for a true std_msgs/Bool on each of these (launch: the monitor, the writers' gates)
    pace_topics: ""            # lockstep: never run more than pace_window ahead of these readers' progress (launch --record / --foxglove)
    pace_window: 5.0           # simulated s (50 ticks; the readers keep 1000 messages a topic)
    sim_params_file: ""        # "" = config/params/sim.yaml (physics and sensors)
    arbiter_id: ""             # accept /arbiter/state only from this arbiter ("" = the first that answers)
antigen_node:
  ros__parameters:
    max_pending: 50            # incomplete ticks kept while waiting for their last message
    start_subscribers: ""      # TOPIC:N of our writers; once matched, ready_output says true (launch)
    ready_output: ""           # latched Bool topic for the sim's ready_topic; "" = none
arbiter_node:
  ros__parameters:
    paratope_file: config/paratope/example.csv   # starting 16 x 8 paratope CSV
    idiotope_file: ""          # "" = config/idiotope.csv (fixed idiotope) or a random start (variable)
    seed: 0                    # run seed: the variable idiotope's start (own stream); launch passes sim_node's
    save_paratope_to: ""       # write the final paratope here (at shutdown / run end); "" = no
    stale_periods: 2.0         # stop the robot when /antigens is older than this many periods
    arbiter_id: ""             # identity sent in /arbiter/state ("" = node name, pid and a random token)
    start_subscribers: ""      # TOPIC:N of our writers; once matched, ready_output says true (launch)
    ready_output: ""           # latched Bool topic for the sim's ready_topic; "" = none
idiotypic_launch:
  ros__parameters:
    # One graph per ROS_DOMAIN_ID (nodes/isolation.py): before starting, the launcher looks at
    # its domain this long for nodes with the graph's names or publishers on its topics.
    # The project's processes announce themselves every 0.1 s (config/fastdds.xml): a graph
    # already there was seen within 0.6 s here. A node of another program (Fast DDS's 3 s
    # period) may be seen only later, by the run's guard (guard_period).
    isolation_window: 1.0      # wall s of discovery before deciding the domain is free
    guard_period: 0.5          # wall s between looks for foreign publishers during a run
    auto_domains: [1, 100]     # --domain-id auto: first free id in this range (inclusive)
    progress_every: 30.0       # simulated s between progress lines when stderr is not a terminal
idiotypic_topic:
  ros__parameters:
    # `idiotypic topic list|info|hz` answer once the graph they see stayed unchanged for
    # settle_time (a node already running can take up to Fast DDS's 3 s announcement period
    # to be seen, so a shorter quiet spell is not proof that discovery is complete), waiting
    # at most --spin-time (default spin_time).
    settle_time: 3.5           # wall s without a change in nodes, topics or endpoints
    spin_time: 10.0            # wall s: default --spin-time
    # The graph daemon (`idiotypic daemon`, one per ROS domain and discovery range) keeps the
    # graph between calls, as the ros2 daemon does: the first call starts it, later calls ask
    # it (its graph is trusted once it has been up settle_time) and answer at once.
    daemon_idle_timeout: 600.0 # wall s without a call, then the daemon exits
    daemon_quiet: 0.2          # wall s its graph must be unchanged, and since the request came, before it answers
