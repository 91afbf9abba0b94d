# Settings of `idiotypic anatomy` (where a run's time went; README "Where a run's time went").
# Ranges and meanings: idiotypic_robot.params.table ANATOMY. Not a node's parameters.
idiotypic_anatomy:
  ros__parameters:
    stuck_distance: 0.25   # m: stuck if the robot stays this close to where a window began ...
    stuck_periods: 10      # ... for this many arbitration periods
    cycle_max_period: 3    # patterns of 1 to this many winners are searched for repeats
    cycle_min_repeats: 5   # a pattern repeated this many times in a row is a cycle
    table_rows: 10         # rows of each list in the text table (--json has every row)
    # Traps (README "Where a run's time went"; experiments/anatomy_traps.py):
    wedged_periods: 10     # periods in a row in which every tick's move was refused: wedged
    loop_periods: 20       # a loop: at least this many periods in a row ...
    loop_min_antibodies: 2 # ... whose winners cycle between this many ...
    loop_max_antibodies: 3 # ... to this many antibodies ...
    loop_min_turns: 2      # ... each winning at least this many separate stretches of it ...
    loop_progress_tolerance: 0.25  # m: ... at a positive mean reward, route_left down <= this
    wander_factor: 2.0     # a room whose time exceeds this times the median room time: wandering
