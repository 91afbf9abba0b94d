name: maze
scale: 0.655634
obstacle_scale: 0.667989
finish_area: 1000
doorway_width: 1.08486
blocking_thickness: 0.05
marker_defaults:
  size: 0.25
  height: 0.45
  color: cyan
start:
  x: 1.8
  y: 1.8
  yaw_deg: 0.0
walls:
- from:
  - 0.0
  - 0.0
  to:
  - 27.0
  - 0.0
  thickness: 0.2
- from:
  - 27.0
  - 0.0
  to:
  - 27.0
  - 18.0
  thickness: 0.2
- from:
  - 27.0
  - 18.0
  to:
  - 0.0
  - 18.0
  thickness: 0.2
- from:
  - 0.0
  - 18.0
  to:
  - 0.0
  - 0.0
  thickness: 0.2
- from:
  - 9.0
  - 0.0
  to:
  - 9.0
  - 9.0
  thickness: 0.15
- from:
  - 18.0
  - 0.0
  to:
  - 18.0
  - 9.0
  thickness: 0.15
- from:
  - 18.0
  - 9.0
  to:
  - 27.0
  - 9.0
  thickness: 0.15
- from:
  - 18.0
  - 9.0
  to:
  - 18.0
  - 18.0
  thickness: 0.15
- from:
  - 9.0
  - 9.0
  to:
  - 9.0
  - 18.0
  thickness: 0.15
- from:
  - 0.0
  - 9.0
  to:
  - 9.0
  - 9.0
  thickness: 0.15
- from:
  - 9.0
  - 9.0
  to:
  - 18.0
  - 9.0
  thickness: 0.15
obstacles:
- type: box
  center:
  - 4.5
  - 4.2
  size:
  - 1.2
  - 1.2
  yaw_deg: 20.0
- type: cylinder
  center:
  - 6.9
  - 1.95
  radius: 0.35
- type: box
  center:
  - 1.8
  - 6.9
  size:
  - 1.6
  - 0.5
  yaw_deg: 0.0
- type: cylinder
  center:
  - 6.9
  - 5.25
  radius: 0.3
- type: box
  center:
  - 3.9
  - 8.25
  size:
  - 1.0
  - 0.6
  yaw_deg: 0.0
- type: box
  center:
  - 12.3
  - 4.8
  size:
  - 2.2
  - 0.4
  yaw_deg: 0.0
- type: cylinder
  center:
  - 15.0
  - 6.45
  radius: 0.4
- type: box
  center:
  - 13.95
  - 1.65
  size:
  - 0.8
  - 0.8
  yaw_deg: 30.0
- type: box
  center:
  - 16.95
  - 5.1
  size:
  - 0.6
  - 1.6
  yaw_deg: 0.0
- type: cylinder
  center:
  - 10.8
  - 1.8
  radius: 0.3
- type: cylinder
  center:
  - 21.0
  - 3.6
  radius: 0.5
- type: box
  center:
  - 24.75
  - 4.8
  size:
  - 1.6
  - 0.4
  yaw_deg: 0.0
- type: box
  center:
  - 20.4
  - 7.2
  size:
  - 0.6
  - 0.6
  yaw_deg: 45.0
- type: cylinder
  center:
  - 23.1
  - 1.35
  radius: 0.3
- type: box
  center:
  - 22.5
  - 13.5
  size:
  - 1.5
  - 1.5
  yaw_deg: 10.0
- type: cylinder
  center:
  - 25.5
  - 15.9
  radius: 0.4
- type: cylinder
  center:
  - 20.4
  - 11.4
  radius: 0.35
- type: box
  center:
  - 24.6
  - 11.4
  size:
  - 0.5
  - 1.0
  yaw_deg: 0.0
- type: box
  center:
  - 13.5
  - 13.8
  size:
  - 3.0
  - 0.4
  yaw_deg: -30.0
- type: cylinder
  center:
  - 11.25
  - 15.9
  radius: 0.4
- type: box
  center:
  - 15.9
  - 10.5
  size:
  - 0.8
  - 0.8
  yaw_deg: 0.0
- type: cylinder
  center:
  - 16.5
  - 13.95
  radius: 0.3
- type: cylinder
  center:
  - 6.9
  - 15.0
  radius: 0.35
- type: box
  center:
  - 2.25
  - 11.1
  size:
  - 1.0
  - 0.6
  yaw_deg: 0.0
- type: cylinder
  center:
  - 6.45
  - 10.35
  radius: 0.25
rooms:
- name: A
  polygon:
  - - 0.0
    - 0.0
  - - 9.0
    - 0.0
  - - 9.0
    - 9.0
  - - 0.0
    - 9.0
- name: B
  polygon:
  - - 9.0
    - 0.0
  - - 18.0
    - 0.0
  - - 18.0
    - 9.0
  - - 9.0
    - 9.0
- name: C
  polygon:
  - - 18.0
    - 0.0
  - - 27.0
    - 0.0
  - - 27.0
    - 9.0
  - - 18.0
    - 9.0
- name: D
  polygon:
  - - 18.0
    - 9.0
  - - 27.0
    - 9.0
  - - 27.0
    - 18.0
  - - 18.0
    - 18.0
- name: E
  polygon:
  - - 9.0
    - 9.0
  - - 18.0
    - 9.0
  - - 18.0
    - 18.0
  - - 9.0
    - 18.0
- name: F
  polygon:
  - - 0.0
    - 9.0
  - - 9.0
    - 9.0
  - - 9.0
    - 18.0
  - - 0.0
    - 18.0
doorways:
- from: A
  to: B
  at:
  - 9.0
  - 7.2
  marker: {}
- from: B
  to: C
  at:
  - 18.0
  - 1.8
  marker: {}
- from: C
  to: D
  at:
  - 25.2
  - 9.0
  marker: {}
- from: D
  to: E
  at:
  - 18.0
  - 16.2
  marker: {}
- from: E
  to: F
  at:
  - 9.0
  - 10.8
  marker: {}
goal:
  line:
  - - 4.5
    - 9.075
  - - 4.5
    - 17.9
  thickness: 0.05
  marker:
    size: 1.0
    height: 0.45
