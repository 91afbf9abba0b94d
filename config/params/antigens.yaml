# Antigen thresholds (Table I, reconstructed), a ROS 2 params file for antigen_node.
antigen_node:
  ros__parameters:
    object_distance: 0.8     # m, laser minimum below this presents an obstacle antigen (0-2)
    average_threshold: 1.5   # m, average laser reading at or above: open space (3), else enclosed (4)
    rear_distance: 0.3       # m, mean rear sonar below this presents "blocked behind" (6)
    marker_min_area: 1       # px, smallest marker blob that counts as "door marker seen" (7)
