# Recorder (bag writer) parameters, a ROS 2 params file for recorder_node.
# Sensor frame poses come from sim.yaml (laser_x, sonar_*, camera_*) so /tf_static matches
# what the simulator measures; only the heights the simulator does not need are here.
recorder_node:
  ros__parameters:
    output: ""                  # .mcap file; "" = bags/run-<date>-<time>.mcap
    overwrite: false            # replace an existing output file
    all_topics: true            # record every topic found on the graph (plus `topics`)
    topics: []                  # topics to record even when all_topics is false
    exclude: ["/parameter_events"]
    include_hidden: false       # also record hidden topics (a name part starting with _)
    discovery_period: 0.5       # s of wall time between looks for new topics
    qos_depth: 1000             # keep-last depth of each subscription (its message cache)
    chunk_size: 786432          # bytes of serialised messages per zstd chunk (rosbag2 default)
    flush_period: 0.5           # s of wall time: a chunk is closed and flushed at least this often
    min_free_mb: 64             # refuse to start with less free space on the output disk
    drain_time: 0.5             # s, at shutdown: keep taking queued messages for at most this
    tf_from_odom: true          # write /tf (odom -> base_link) from /odom and /tf_static
    odom_topic: /odom
    base_frame: base_link
    laser_frame: laser
    camera_frame: camera
    sonar_frame_prefix: sonar_rear_   # frames sonar_rear_0 .. sonar_rear_7
    laser_z: 0.3                # m above the floor (SICK LMS200 on a P3DX top plate)
    sonar_z: 0.2                # m above the floor (rear sonar ring)
    sim_params_file: ""         # "" = config/params/sim.yaml (sensor x, y, headings)
    # Start gate of `idiotypic launch --record` (the launcher sets these).
    wait_topics: []             # topics that must be recorded (subscribed, matched) before ready
    ready_input: ""             # latched Bool topic that must say true first; "" = none
    ready_output: ""            # latched Bool topic: true once ready; "" = none
    ready_settle: 0.5           # wall s every wait topic must stay matched before ready
    # Lockstep flow control (the launcher sets the topic; the sim paces itself on it).
    progress_topic: ""          # latched rosgraph_msgs/Clock: the /clock time taken so far; "" = none
    progress_period: 1.0        # simulated s between progress messages (under the sim's pace_window)
    run_metadata: ""            # JSON object of strings describing the run, stored in the bag
    log_time: receive           # receive = node clock on arrival; publication = when published (sim time with use_sim_time)
