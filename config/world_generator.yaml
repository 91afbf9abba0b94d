# World generator (`idiotypic world generate`, and protocols' `world: {generate: {...}}`):
# every default, range and choice of the generator, read by sim/world/generator.py, the CLI
# and the protocol checker. Units: metres, degrees. Format of the worlds it writes:
# worlds/README.md. The same options and seed always give the same file, byte for byte.

# ---- options (a user may set these; `default` is used when an option is not given) ----------
options:
  seed: {min: 0, max: 2147483647}            # the world's random seed (no default: required)
  rooms: {default: 6, min: 2, max: 16}       # rooms passed in order; at most the grid's cells
  size: {default: 9.0, min: 5.0, max: 20.0}  # m, side of every square room (wall centre lines)
  obstacles: {default: [3, 5], min: 0, max: 12}   # boxes + cylinders per room, LO-HI drawn uniformly
  door_width: {default: 1.2, min: 0.8, max: 4.0}  # m, every doorway's gap; also at most
                                                  # size - 2 * door_corner_margin

# ---- layout ----------------------------------------------------------------------------------
grid: [4, 4]               # columns x rows of cells the rooms' route is drawn on (self-avoiding)
outer_wall_thickness: 0.2  # m, walls with a room on one side only
partition_thickness: 0.15  # m, walls between two rooms (a doorway only between consecutive ones)
door_corner_margin: 0.8    # m, least distance from a doorway's gap edge to its wall's end
room_names: ABCDEFGHIJKLMNOP   # one letter per room in route order (at least options.rooms.max)
name_format: "gen-s{seed}"     # the world's `name` (run ids use it: S1/gen-s7/P1/s10/...)

# ---- the world file's fixed values (as worlds/maze.yaml has them) -----------------------------
finish_area: 1000          # px, goal blob that ends a run
blocking_thickness: 0.05   # m, the line closing a doorway once passed
marker: {size: 0.25, height: 0.45, color: cyan}   # doorway markers: in the gap at camera height
goal: {inset: 0.1, thickness: 0.05, marker_size: 1.0, marker_height: 0.45}
# The final line runs across the last room through its centre, parallel to the wall of the
# doorway the robot enters by, from wall to wall (its ends `inset` m inside the room's edges,
# at the inner face of an outer wall), its coloured face towards that doorway.

# ---- start ----------------------------------------------------------------------------------
start_margin: 1.2          # m, least distance from the start to the first room's walls
yaw_step_deg: 15.0         # the start yaw is a random multiple of this

# ---- obstacles ------------------------------------------------------------------------------
box_probability: 0.5       # an obstacle is a box with this probability, else a cylinder
box_length: [0.4, 2.4]     # m, drawn uniformly
box_width: [0.3, 1.2]      # m
cylinder_radius: [0.25, 0.5]   # m
wall_gap: 0.1              # m, least gap between an obstacle and its room's wall faces
obstacle_gap: 0.1          # m, least gap between two obstacles (bounding circles of boxes)
door_clearance: 1.5        # m, obstacles keep this far from every doorway's gap centre
start_clearance: 1.0       # m, ... from the start pose
goal_clearance: 1.0        # m, ... from the goal line
placement_tries: 200       # draws per obstacle before the room gets one obstacle fewer
proof_attempts: 60         # worlds proven (loader's solvability proof) before giving up
decimals: 2                # coordinates rounded to this many decimals (angles to one)
