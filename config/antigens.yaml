# Table I (reconstructed; see README "Reconstructed tables"). The paper's table is lost.
# Each antigen presents under a condition on the sensor summary; the thresholds it names are
# antigen_node parameters (config/params/antigens.yaml). Priority 1 is the highest: the
# dominant antigen is the presenting one with the smallest priority number.
antigens:
  - {id: 0, name: object right, priority: 5, when: "min_range < object_distance and min_sector in 5-7"}
  - {id: 1, name: object centre, priority: 4, when: "min_range < object_distance and min_sector in 3-4"}
  - {id: 2, name: object left, priority: 6, when: "min_range < object_distance and min_sector in 0-2"}
  - {id: 3, name: open space, priority: 8, when: "average >= average_threshold"}
  - {id: 4, name: enclosed, priority: 3, when: "average < average_threshold"}
  - {id: 5, name: stalled, priority: 1, when: "stall flag set"}
  - {id: 6, name: blocked behind, priority: 2, when: "rear_mean < rear_distance"}
  - {id: 7, name: door marker seen, priority: 7, when: "a marker-coloured blob is visible"}
