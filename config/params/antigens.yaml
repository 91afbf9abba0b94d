# Calibrated by `idiotypic calibrate paper-s1 --out results/calibration-s1 --trials 512`: trial-0366 of study results/calibration-s1/study.db (plan 80aa0cc6ff0741c6), distance 0.5372.
# The base file follows with the calibrated values in place.
# Antigen thresholds (Table I, reconstructed), a ROS 2 params file for antigen_node.
antigen_node:
  ros__parameters:
    object_distance: 0.964615 # m, laser minimum below this presents an obstacle antigen (0-2)
    average_threshold: 1.10257 # m, average laser reading at or above: open space (3), else enclosed (4)
    rear_distance: 0.367773  # m, mean rear sonar below this presents "blocked behind" (6)
    # Which rear sonars (indices 0-7, the ARIA poses of sim.yaml: 0 and 7 face sideways, 3 and
    # 4 straight back) the "blocked behind" mean is taken over. The paper: "The condition
    # parameters are selected from the results of conducting pre-trials that enabled the door
    # tracking task to be carried out efficiently using system S1" (section V-B).
    rear_sonars: [0, 1, 2, 3, 4, 5, 6, 7]
    marker_min_area: 94      # px, smallest marker blob that counts as "door marker seen" (7)
