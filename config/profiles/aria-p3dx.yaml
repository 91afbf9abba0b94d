# Robot profile aria-p3dx: the real Pioneer P3DX instead of Stage 2.0.1's pioneer2dx, laid
# over config/params/sim.yaml (a partial sim_node params file: keys not given keep sim.yaml's
# values). Use it with `--params config/profiles/aria-p3dx.yaml`, or load it with
# SimParams.profile("aria-p3dx").
#   ARIA p3dx.p footprint 511 x 425 mm, 9 kg; the eight rear sonars at the ARIA poses of
#   SPEC section 7; commands clipped and ramped (P3DX controller limits), ten substeps per
#   tick refused on contact; actuation and laser noise; a pinhole camera 0.1 m ahead of the
#   centre counting each marker face's pixels.
sim_node:
  ros__parameters:
    substeps: 10
    contact_model: stage
    robot_length: 0.511
    robot_width: 0.425
    footprint_x: [0.2555, -0.2555, -0.2555, 0.2555]
    footprint_y: [0.2125, 0.2125, -0.2125, -0.2125]
    robot_mass: 9.0
    realtime_standin: actuation
    command_jitter_ticks: 0
    motion_noise_std: 0.05
    turn_noise_std: 0.05
    laser_noise_std: 0.01
    sonar_x: [-0.157, -0.203, -0.237, -0.255, -0.255, -0.237, -0.203, -0.157]
    sonar_y: [-0.136, -0.119, -0.078, -0.027, 0.027, 0.078, 0.119, 0.136]
    sonar_heading_deg: [-90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0]
    sonar_cone_deg: 20.0
    camera_model: pinhole
    camera_x: 0.1
    camera_range_max: 20.0
    blob_min_area: 1
