# Settings of `idiotypic anatomy` (where a run's time went; README "Where a run's time went").
# Ranges and meanings: idiotypic_robot.params.table ANATOMY. Not a node's parameters.
idiotypic_anatomy:
  ros__parameters:
    stuck_distance: 0.25   # m: stuck if the robot stays this close to where a window began ...
    stuck_periods: 10      # ... for this many arbitration periods
    cycle_max_period: 3    # patterns of 1 to this many winners are searched for repeats
    cycle_min_repeats: 5   # a pattern repeated this many times in a row is a cycle
    table_rows: 10         # rows of each list in the text table (--json has every row)
