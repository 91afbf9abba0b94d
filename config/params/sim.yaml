# Calibrated by `idiotypic calibrate paper-s1 --out results/calibration-s1 --trials 512`: trial-0366 of study results/calibration-s1/study.db (plan 80aa0cc6ff0741c6), distance 0.5372.
# The base file follows with the calibrated values in place.
# Simulator parameters (SPEC sections 7 and 9), a ROS 2 params file for sim_node.
# `idiotypic run` and the tests read the same file through SimParams.from_yaml().
# Units: metres, seconds, radians unless the name says _deg (REP-103).
#
# Profile stage-2.0.1 (the default): the simulator as the paper ran it, Stage 2.0.1 (rtv/Stage
# release 2.0.1, commit 8188056df53e; SPEC section 9): its pioneer2dx body, its position
# model, its sensors and blob finder, no noise. What real-time running gave the paper's runs
# is replaced by `realtime_standin` below. The other profile, aria-p3dx (the real robot's
# ARIA footprint, ramped and clipped commands, actuation and laser noise, a pinhole camera),
# is config/profiles/aria-p3dx.yaml, a params file laid over this one
# (`--params config/profiles/aria-p3dx.yaml`).
sim_node:
  ros__parameters:
    # One control tick lasts 1 / control_rate of control.yaml (0.1 s at 10 Hz).
    # One Stage update per control tick (Stage's default interval_sim, 100 ms).
    substeps: 1                # motion substeps per tick
    # How the robot meets walls, obstacles and closed doorways:
    #   stage-2.0.1 | stage-2.0.1-exact | stage | physics.
    # stage-2.0.1 (default): Stage 2.0.1's position model (src/model.c, model_position.c) on
    #   Stage's occupancy raster: every obstacle's outline is rendered into square cells of the
    #   world file's `resolution` (0.02 m unless given, Stage's default) and each edge of the
    #   body is traced through them at the new pose, a hit being any traced cell holding an
    #   outline (model.c stg_model_test_collision); the laser and sonars trace their rays
    #   through the same cells. The command is the velocity (no clamp, no ramp); one Euler step
    #   per update; a move that hits is redone in fifths of the step until one hits (Stage:
    #   no limit; here creep_max_steps), the last free fifth kept, velocity zeroed, stall set;
    #   a free move clears stall, a zero command leaves it.
    #   max_linear_speed ... stop_angular_decel below do not apply.
    # stage-2.0.1-exact: the same position model testing the exact polygons (areas) and
    #   casting exact rays.
    # stage: ramped substeps, as Stage's position model, a substep whose result would make the
    #   footprint overlap anything solid is not taken: the pose stays, the wheels stop, the
    #   stall flag is set; no sliding. The rest of that tick the robot stands; it can turn or
    #   back away at once.
    # physics: pymunk's contact solver (mass, friction, the robot slides along walls);
    #   robot_mass, wall_friction and the stall_* values below apply to it only.
    contact_model: stage-2.0.1
    creep_max_steps: 1000      # fifth-steps at most in one refused move (stage-2.0.1)
    # Stage 2.0.1 has no P3DX: its Pioneer is pioneer2dx (worlds/pioneer.inc), size 0.44 x
    # 0.33 m, an 8-point chamfered outline stretched to that size and drawn at origin
    # [-0.04 0 0], i.e. 0.04 m behind the rotation centre. mass 15 kg (unused by Stage).
    robot_length: 0.44
    robot_width: 0.33
    footprint_x: [0.18, 0.103478, -0.183478, -0.26, -0.26, -0.183478, 0.103478, 0.18]
    footprint_y: [0.055, 0.165, 0.165, 0.055, -0.055, -0.165, -0.165, -0.055]
    robot_mass: 15.0
    max_linear_speed: 2.0      # m/s, commands are clipped to this (antibody M)
    max_angular_speed: 3.0     # rad/s
    max_linear_accel: 4.0      # m/s^2, wheel speed ramps towards the command at most this fast
    max_angular_accel: 8.0     # rad/s^2
    # A commanded stop (v = w = 0, e.g. the /cmd_vel watchdog) brakes harder, like the
    # P3DX controller's stop deceleration: 2 m/s to rest within one 0.1 s tick.
    stop_linear_decel: 20.0    # m/s^2
    stop_angular_decel: 30.0   # rad/s^2
    # Stage adds no noise: it executes every command exactly. The paper's runs differed
    # because its Player clients ran in real time against the free-running simulator: a
    # command took effect at whichever 100 ms update came next, and the sensors were read
    # whenever the client's loop got to them. realtime_standin says what stands in for that
    # here (SPEC section 9: timing, never the commands), drawn from the run's seed so that
    # runs with different seeds differ:
    #   none: every command starts on its tick and the sensors are read on time;
    #   jitter: each new command starts 0..command_jitter_ticks ticks late (uniform), the
    #     previous one running meanwhile (so a command lasts 10 updates, give or take the
    #     difference of two delays);
    #   timing: jitter, and each tick's readings (laser, sonars, blobs, stall, pose) are those
    #     of 0..sensor_lag_ticks ticks earlier (uniform, drawn per tick);
    #   actuation (the aria-p3dx profile's, not Stage's): every tick the commanded speed is
    #     scaled by (1 + N(0, motion_noise_std)) and N(0, turn_noise_std) rad/s is added to
    #     the yaw rate.
    realtime_standin: actuation
    command_jitter_ticks: 3
    sensor_lag_ticks: 1
    motion_noise_std: 0.0956189
    turn_noise_std: 0.0956189  # rad/s
    wall_friction: 0.5         # Coulomb friction robot/wall (how much it slides along walls)
    # Stall flag (Player/Stage position2d "stall"). stage: a motion step of the tick was
    # refused. physics: contact with the world during the tick and the achieved motion below
    # stall_fraction of the commanded motion.
    stall_fraction: 0.5
    stall_min_speed: 0.02      # m/s, commanded linear speed below this counts as "not moving"
    stall_min_rate: 0.05       # rad/s, same for turning
    # SICK LMS200 (worlds/sick.inc: 0-8 m, 180 deg, 361 samples, index 0 = -90 deg, right),
    # at the rotation centre, no noise.
    laser_beams: 361
    laser_fov_deg: 180.0
    laser_range_max: 8.0
    laser_range_min: 0.0
    laser_noise_std: 0.0       # m, Gaussian noise on each return; 0 = exact (Stage)
    laser_x: 0.0               # m ahead of the robot centre (the paper measures from the centre)
    # The eight rear sonars of pioneer2dx (worlds/pioneer.inc p2dx_sonar 8-15), about the
    # rotation centre: x, y in m, heading in deg. Stage's ranger: 0-5 m, a 15 deg cone cast as
    # 3 rays at the centres of its thirds (-5, 0, +5 deg), the nearest echo wins; here the
    # rays spread evenly from edge to edge of sonar_cone_deg, so 10 deg gives those rays.
    sonar_x: [-0.155, -0.195, -0.23, -0.25, -0.25, -0.23, -0.195, -0.155]
    sonar_y: [-0.13, -0.115, -0.08, -0.025, 0.025, 0.08, 0.115, 0.13]
    sonar_heading_deg: [-90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0]
    sonar_range_max: 5.0
    sonar_cone_deg: 10.0       # edge rays' spread (Stage: 15 deg cone, rays at -5, 0, +5)
    sonar_rays: 3
    sonar_noise_std: 0.0       # m
    # Fixed camera (Canon VCC4 at pan 0, tilt 0) and blob finder. camera_model:
    #   stage (default): Stage 2.0.1's blobfinder (src/model_blobfinder.c) on a ptz at the
    #     robot's pose, zoom 60 deg, 80 x 60 image, range 8 m: one ray per column, adjacent
    #     columns of a colour make a blob, its rows drawn for a blob_object_height object at
    #     the centre column's range, area = (right - left) x (bottom - top) (0 for one column).
    #   pinhole: counts the pixel centres inside each marker face's projection (camera_z,
    #     marker_samples apply to it only).
    camera_model: stage
    blob_object_height: 0.6    # m, Stage's fixed "robotHeight"
    camera_fov_deg: 60.0       # horizontal (the ptz zoom); rows cover fov / height each
    camera_width: 80
    camera_height_px: 60
    camera_x: 0.0              # m ahead of the robot centre (the ptz sits at the robot's pose)
    camera_z: 0.45             # m above the floor
    camera_range_max: 8.0      # m, markers further away are not reported
    blob_min_area: 0           # px, smaller blobs are not reported (Stage reports every blob)
    marker_samples: 9          # points across a marker tested for occlusion
    # Robot clearance used by the solvability check and world validation (m).
    plan_resolution: 0.05
    # Known colour names for world files ("#RRGGBB").
    colors:
      cyan: "#00FFFF"
      red: "#FF0000"
      green: "#00FF00"
      blue: "#0000FF"
      yellow: "#FFFF00"
      magenta: "#FF00FF"
