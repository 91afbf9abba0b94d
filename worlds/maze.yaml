# Calibrated by `idiotypic calibrate paper-s1 --out results/calibration-s1 --trials 512`: trial-0366 of study results/calibration-s1/study.db (plan 80aa0cc6ff0741c6), distance 0.5372.
# The base file follows with the calibrated values in place.
# Maze World (SPEC section 7; paper Fig. 2 reconstructed): six rooms A-F passed in order
# A -> B -> C -> D -> E -> F. Format, sizes and a layout sketch (computed from this file):
# worlds/README.md. Mirror World (worlds/mirror.yaml) is generated from this file:
#   python -m idiotypic_robot.sim.world.make_mirror worlds/maze.yaml worlds/mirror.yaml
name: maze
# The layout below is drawn on a 27 x 18 m grid; `scale` multiplies every coordinate and
# obstacle size (not wall thickness, doorway width or markers), `obstacle_scale` the obstacles'
# sizes again (the S1 calibration searches both, with doorway_width).
scale: 0.681853
obstacle_scale: 0.97082
finish_area: 1000          # px in the 80 x 60 blob image: the goal marker blob that ends a run
doorway_width: 1.09074     # m, every doorway's gap unless it gives its own `width`
blocking_thickness: 0.05   # m, the line that closes a doorway once the robot has passed it
marker_defaults: {size: 0.25, height: 0.45, color: cyan}  # doorway markers: in the gap at camera height
start: {x: 1.8, y: 1.8, yaw_deg: 0.0}
walls:
  # outer shell
  - {from: [0.0, 0.0], to: [27.0, 0.0], thickness: 0.2}
  - {from: [27.0, 0.0], to: [27.0, 18.0], thickness: 0.2}
  - {from: [27.0, 18.0], to: [0.0, 18.0], thickness: 0.2}
  - {from: [0.0, 18.0], to: [0.0, 0.0], thickness: 0.2}
  # partitions
  - {from: [9.0, 0.0], to: [9.0, 9.0], thickness: 0.15}     # A | B
  - {from: [18.0, 0.0], to: [18.0, 9.0], thickness: 0.15}   # B | C
  - {from: [18.0, 9.0], to: [27.0, 9.0], thickness: 0.15}   # C | D
  - {from: [18.0, 9.0], to: [18.0, 18.0], thickness: 0.15}  # E | D
  - {from: [9.0, 9.0], to: [9.0, 18.0], thickness: 0.15}    # F | E
  - {from: [0.0, 9.0], to: [9.0, 9.0], thickness: 0.15}     # A | F (no door)
  - {from: [9.0, 9.0], to: [18.0, 9.0], thickness: 0.15}    # B | E (no door)
obstacles:
  # room A: start bottom-left, door top-right
  - {type: box, center: [4.5, 4.2], size: [1.2, 1.2], yaw_deg: 20.0}
  - {type: cylinder, center: [6.9, 1.95], radius: 0.35}
  - {type: box, center: [1.8, 6.9], size: [1.6, 0.5], yaw_deg: 0.0}
  - {type: cylinder, center: [6.9, 5.25], radius: 0.3}
  - {type: box, center: [3.9, 8.25], size: [1.0, 0.6], yaw_deg: 0.0}
  # room B: enter top-left, leave bottom-right
  - {type: box, center: [12.3, 4.8], size: [2.2, 0.4], yaw_deg: 0.0}
  - {type: cylinder, center: [15.0, 6.45], radius: 0.4}
  - {type: box, center: [13.95, 1.65], size: [0.8, 0.8], yaw_deg: 30.0}
  - {type: box, center: [16.95, 5.1], size: [0.6, 1.6], yaw_deg: 0.0}
  - {type: cylinder, center: [10.8, 1.8], radius: 0.3}
  # room C: enter bottom-left, leave through the ceiling on the right
  - {type: cylinder, center: [21.0, 3.6], radius: 0.5}
  - {type: box, center: [24.75, 4.8], size: [1.6, 0.4], yaw_deg: 0.0}
  - {type: box, center: [20.4, 7.2], size: [0.6, 0.6], yaw_deg: 45.0}
  - {type: cylinder, center: [23.1, 1.35], radius: 0.3}
  # room D: enter bottom-right, leave top-left
  - {type: box, center: [22.5, 13.5], size: [1.5, 1.5], yaw_deg: 10.0}
  - {type: cylinder, center: [25.5, 15.9], radius: 0.4}
  - {type: cylinder, center: [20.4, 11.4], radius: 0.35}
  - {type: box, center: [24.6, 11.4], size: [0.5, 1.0], yaw_deg: 0.0}
  # room E: enter top-right, leave bottom-left
  - {type: box, center: [13.5, 13.8], size: [3.0, 0.4], yaw_deg: -30.0}
  - {type: cylinder, center: [11.25, 15.9], radius: 0.4}
  - {type: box, center: [15.9, 10.5], size: [0.8, 0.8], yaw_deg: 0.0}
  - {type: cylinder, center: [16.5, 13.95], radius: 0.3}
  # room F: enter bottom-right, goal mid-way
  - {type: cylinder, center: [6.9, 15.0], radius: 0.35}
  - {type: box, center: [2.25, 11.1], size: [1.0, 0.6], yaw_deg: 0.0}
  - {type: cylinder, center: [6.45, 10.35], radius: 0.25}
rooms:
  - {name: A, polygon: [[0.0, 0.0], [9.0, 0.0], [9.0, 9.0], [0.0, 9.0]]}
  - {name: B, polygon: [[9.0, 0.0], [18.0, 0.0], [18.0, 9.0], [9.0, 9.0]]}
  - {name: C, polygon: [[18.0, 0.0], [27.0, 0.0], [27.0, 9.0], [18.0, 9.0]]}
  - {name: D, polygon: [[18.0, 9.0], [27.0, 9.0], [27.0, 18.0], [18.0, 18.0]]}
  - {name: E, polygon: [[9.0, 9.0], [18.0, 9.0], [18.0, 18.0], [9.0, 18.0]]}
  - {name: F, polygon: [[0.0, 9.0], [9.0, 9.0], [9.0, 18.0], [0.0, 18.0]]}
doorways:
  # `at` is the gap centre on a wall's centre line; the marker defaults to a square above the
  # gap on the from-room side, facing the from-room (override with position / facing_deg).
  - {from: A, to: B, at: [9.0, 7.2], marker: {}}
  - {from: B, to: C, at: [18.0, 1.8], marker: {}}
  - {from: C, to: D, at: [25.2, 9.0], marker: {}}
  - {from: D, to: E, at: [18.0, 16.2], marker: {}}
  - {from: E, to: F, at: [9.0, 10.8], marker: {}}
goal:
  # The final line mid-way through room F, across the room from wall to wall: "its final target
  # mid-way through room F, i.e. it is allowed to stop when the blob area from the final line
  # is greater than 1,000 pixels". Stage's blob finder (the default camera) sees the whole
  # line's face towards the E->F doorway in the marker colour; the pinhole camera of the
  # aria-p3dx profile sees the marker square on it.
  line: [[4.5, 9.075], [4.5, 17.9]]
  thickness: 0.05
  marker: {size: 1.0, height: 0.45}
