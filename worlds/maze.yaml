# Maze World (SPEC section 7; paper Fig. 2 reconstructed): six 6 x 6 m rooms A-F in an
# 18 x 12 m building, passed in order A -> B -> C -> D -> E -> F. Format: worlds/README.md.
# Mirror World (worlds/mirror.yaml) is generated from this file:
#   python -m idiotypic_robot.sim.world mirror worlds/maze.yaml worlds/mirror.yaml
#
#   y=12 +--------+--------+--------+
#        |   F    |   E    |   D    |
#        |  goal  <  E->F  <  D->E  |
#   y=6  +--------+--------+---^----+
#        |   A    >  A->B  |  C->D  |
#        | start  |   B    >   C    |
#   y=0  +--------+--------+--------+
#       x=0      x=6     x=12     x=18
name: maze
finish_area: 1000          # px in the 80 x 60 blob image: the goal marker blob that ends a run
doorway_width: 1.0         # m, every doorway's gap unless it gives its own `width`
blocking_thickness: 0.05   # m, the line that closes a doorway once the robot has passed it
marker_defaults: {size: 0.25, height: 0.8, color: cyan}   # doorway markers: above the gap
start: {x: 1.2, y: 1.2, yaw_deg: 0.0}
walls:
  # outer shell
  - {from: [0.0, 0.0], to: [18.0, 0.0], thickness: 0.2}
  - {from: [18.0, 0.0], to: [18.0, 12.0], thickness: 0.2}
  - {from: [18.0, 12.0], to: [0.0, 12.0], thickness: 0.2}
  - {from: [0.0, 12.0], to: [0.0, 0.0], thickness: 0.2}
  # partitions
  - {from: [6.0, 0.0], to: [6.0, 6.0], thickness: 0.15}     # A | B
  - {from: [12.0, 0.0], to: [12.0, 6.0], thickness: 0.15}   # B | C
  - {from: [12.0, 6.0], to: [18.0, 6.0], thickness: 0.15}   # C | D
  - {from: [12.0, 6.0], to: [12.0, 12.0], thickness: 0.15}  # E | D
  - {from: [6.0, 6.0], to: [6.0, 12.0], thickness: 0.15}    # F | E
  - {from: [0.0, 6.0], to: [6.0, 6.0], thickness: 0.15}     # A | F (no door)
  - {from: [6.0, 6.0], to: [12.0, 6.0], thickness: 0.15}    # B | E (no door)
obstacles:
  # room A: start bottom-left, door top-right
  - {type: box, center: [3.0, 2.8], size: [1.2, 1.2], yaw_deg: 20.0}
  - {type: cylinder, center: [4.6, 1.3], radius: 0.35}
  - {type: box, center: [1.2, 4.6], size: [1.6, 0.5], yaw_deg: 0.0}
  - {type: cylinder, center: [4.6, 3.5], radius: 0.3}
  - {type: box, center: [2.6, 5.5], size: [1.0, 0.6], yaw_deg: 0.0}
  # room B: enter top-left, leave bottom-right
  - {type: box, center: [8.2, 3.2], size: [2.2, 0.4], yaw_deg: 0.0}
  - {type: cylinder, center: [10.0, 4.3], radius: 0.4}
  - {type: box, center: [9.3, 1.1], size: [0.8, 0.8], yaw_deg: 30.0}
  - {type: box, center: [11.3, 3.4], size: [0.6, 1.6], yaw_deg: 0.0}
  - {type: cylinder, center: [7.2, 1.2], radius: 0.3}
  # room C: enter bottom-left, leave through the ceiling on the right
  - {type: cylinder, center: [14.0, 2.4], radius: 0.5}
  - {type: box, center: [16.5, 3.2], size: [1.6, 0.4], yaw_deg: 0.0}
  - {type: box, center: [13.6, 4.8], size: [0.6, 0.6], yaw_deg: 45.0}
  - {type: cylinder, center: [15.4, 0.9], radius: 0.3}
  # room D: enter bottom-right, leave top-left
  - {type: box, center: [15.0, 9.0], size: [1.5, 1.5], yaw_deg: 10.0}
  - {type: cylinder, center: [17.0, 10.6], radius: 0.4}
  - {type: cylinder, center: [13.6, 7.6], radius: 0.35}
  - {type: box, center: [16.4, 7.6], size: [0.5, 1.0], yaw_deg: 0.0}
  # room E: enter top-right, leave bottom-left
  - {type: box, center: [9.0, 9.2], size: [3.0, 0.4], yaw_deg: -30.0}
  - {type: cylinder, center: [7.5, 10.6], radius: 0.4}
  - {type: box, center: [10.6, 7.0], size: [0.8, 0.8], yaw_deg: 0.0}
  - {type: cylinder, center: [11.0, 9.3], radius: 0.3}
  # room F: enter bottom-right, goal mid-way
  - {type: cylinder, center: [4.6, 10.0], radius: 0.35}
  - {type: box, center: [1.5, 7.4], size: [1.0, 0.6], yaw_deg: 0.0}
  - {type: cylinder, center: [4.3, 6.9], radius: 0.25}
rooms:
  - {name: A, polygon: [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]]}
  - {name: B, polygon: [[6.0, 0.0], [12.0, 0.0], [12.0, 6.0], [6.0, 6.0]]}
  - {name: C, polygon: [[12.0, 0.0], [18.0, 0.0], [18.0, 6.0], [12.0, 6.0]]}
  - {name: D, polygon: [[12.0, 6.0], [18.0, 6.0], [18.0, 12.0], [12.0, 12.0]]}
  - {name: E, polygon: [[6.0, 6.0], [12.0, 6.0], [12.0, 12.0], [6.0, 12.0]]}
  - {name: F, polygon: [[0.0, 6.0], [6.0, 6.0], [6.0, 12.0], [0.0, 12.0]]}
doorways:
  # `at` is the gap centre on a wall's centre line; the marker defaults to a square above the
  # gap on the from-room side, facing the from-room (override with position / facing_deg).
  - {from: A, to: B, at: [6.0, 4.8], marker: {}}
  - {from: B, to: C, at: [12.0, 1.2], marker: {}}
  - {from: C, to: D, at: [16.8, 6.0], marker: {}}
  - {from: D, to: E, at: [12.0, 10.8], marker: {}}
  - {from: E, to: F, at: [6.0, 7.2], marker: {}}
goal:
  # The final line: a thin board mid-way through room F carrying the goal marker on the face
  # towards the E->F doorway, at camera height so it fills the image when the robot is close.
  line: [[3.0, 8.4], [3.0, 9.6]]
  thickness: 0.05
  marker: {size: 0.5, height: 0.45}
