# Calibration of S1 on Stage 2.0.1's occupancy raster against the paper's S1 in Maze World
# (issue 25). The first study (paper-s1.yaml, kept with its results in docs/calibration/s1/)
# searched the exact-geometry contacts with actuation noise; this one searches the same free
# values (world layout, Table II, thresholds, rewards: the same ranges) on the raster contacts
# and ranges (sim.yaml contact_model stage-2.0.1), with two new choices: what stands in for
# real-time running (timing only: none, jitter, or jitter + sensor lag; SPEC section 9) and
# the reading of the all-zero stage 1 (network.yaml zero_match; SPEC section 5). Each trial is
# scored on 30 runs (P1-P5 x 6 seeds), as many as the evaluation, so that its figures hold on
# seeds it has not seen.
#
#   idiotypic calibrate config/calibration/paper-s1-raster.yaml --out results/calibration-s1-raster --workers 2
#
# Everything below the first block is as in paper-s1.yaml; see there for the file's format.
# The paper set its condition parameters "from the results of conducting pre-trials ... using
# system S1" and calls its scoring values arbitrary; the values below that the text leaves
# open are searched for those whose S1 runs come closest to the paper's own S1 figures. S2 and
# S3 are never run here (a system other than S1 is refused), and the seeds are disjoint from
# every protocol's in config/experiments/ (checked).
#
# Free parameters (`parameters:`), one entry each:
#   file:   a YAML file under config/ (params/learning.yaml, params/antigens.yaml,
#           params/sim.yaml, antibodies.yaml), or `world`: the calibration's world file (its
#           layout keys scale, obstacle_scale, doorway_width, ...; each trial's world is
#           written content-addressed to the cache and checked before its runs: a layout the
#           loader refuses scores gate_offset + 1); the value must already be in it
#   node + key:          a key of a ROS 2 params file's node section (NODE.ros__parameters.KEY)
#   key alone:           a top-level key (antibodies.yaml track_turn_deg)
#   table + row + field: a field of one row of a table (antibodies[13].speed; row = id)
#   low, high (+ log: true for a log scale, type: int for integers): sampled in [low, high]
#   choices: a list, or a mapping label -> value (the study shows the label)
#   of: NAME + low/high: value = factor x NAME's value, the factor sampled in [low, high]
#   of: NAME + factor F: value = F x NAME's value, nothing sampled (mirror pairs: F = 1 or -1)
#   enabled: false       left out of the search (the key need not exist yet)
# Every sampled value keeps the sign of the value it replaces (a reverse antibody stays
# reverse, a right turn stays right) and the extremes of every range must pass the file's own
# loader: both are checked before the first run. Floats are rounded to 6 significant digits.
#
# Objective (`targets:`, `objective:`): each target aggregates one field of the run summary
# (`idiotypic run --json`) over a trial's runs - mean, min or max of a per-run field, or
# pooled_mean of a field of every long stall sequence of every run (as `idiotypic report`
# pools them). The distance minimised is
#     D = sum_k w_k e_k / sum_k w_k,   e_k = |reached_k - value_k| / scale_k
# scale_k = |value_k| unless given: a weighted mean relative error (D = 0.1: 10% off on
# average). A measure with no value at all (no long stall sequence in any run) has
# e_k = objective.missing_error. A run that hits the timeout counts with t = the timeout
# (a lower bound of its time, so it pulls mean t up) and its stalls and rates as measured up
# to then, and it counts against `finished` (fraction of runs that finish; the paper's S1
# finished every run, max t 485 s). A trial in which a run fails (an error, not a timeout)
# is recorded as failed and scores nothing.
# Finishing is a gate (objective.finish_gate): a trial in which fewer runs finish than that
# fraction scores gate_offset + (1 - mean progress) instead of D, progress being 1 for a
# finished run and else the share of the route (doorway centres in order, then the goal
# line) it covered; so the search sees how far unfinished runs got, and any trial through the
# gate beats any trial short of it.
# Pruning (search.prune): the runs go seed by seed (each seed covers every paratope); after
# after_runs runs a trial reports its value so far, and Optuna's MedianPruner stops it there
# when that is worse than the median of earlier trials at the same point.
name: paper-s1-raster
description: S1 in Maze World on Stage 2.0.1's raster against the paper's S1 figures (every run finishes; mean t 277 s, n_s 45, ...)
system: S1
world: maze.yaml
paratopes: [P1, P2, P3, P4, P5]
seeds: [100, 101, 102, 103, 104, 105]   # evaluation protocols use 0-29; pre-trials 1-2
runs_per_trial: 30            # = paratopes x seeds; at least 20
timeout: 1200                 # simulated s per run, as in every protocol

parameters:
  # Reward scales (config/params/learning.yaml; paper V-E, SPEC section 6). The text fixes
  # sector_change_divisor ("reduced by a factor of 4"): not searched.
  obstacle_gain:            {file: params/learning.yaml, node: arbiter_node, key: obstacle_gain, low: 0.05, high: 2.0, log: true}
  obstacle_reverse_penalty: {file: params/learning.yaml, node: arbiter_node, key: obstacle_reverse_penalty, low: 0.005, high: 0.3, log: true}
  enclosed_gain:            {file: params/learning.yaml, node: arbiter_node, key: enclosed_gain, low: 0.02, high: 1.0, log: true}
  enclosed_reverse_penalty: {file: params/learning.yaml, node: arbiter_node, key: enclosed_reverse_penalty, low: 0.005, high: 0.3, log: true}
  global_gain:              {file: params/learning.yaml, node: arbiter_node, key: global_gain, low: 0.01, high: 1.0, log: true}
  move_gain:                {file: params/learning.yaml, node: arbiter_node, key: move_gain, low: 0.05, high: 2.0, log: true}
  move_threshold:           {file: params/learning.yaml, node: arbiter_node, key: move_threshold, low: 0.005, high: 0.1, log: true}
  no_move_penalty:          {file: params/learning.yaml, node: arbiter_node, key: no_move_penalty, low: 0.002, high: 0.3, log: true}
  fast_speed:               {file: params/learning.yaml, node: arbiter_node, key: fast_speed, low: 0.1, high: 0.9}
  fast_reward:              {file: params/learning.yaml, node: arbiter_node, key: fast_reward, low: 0.01, high: 0.3, log: true}
  # "Slower antibodies receive a small penalty": already a fraction (< 1) of the fast reward.
  slow_penalty_fraction:    {file: params/learning.yaml, node: arbiter_node, key: slow_penalty_fraction, low: 0.05, high: 0.9}
  in_sight_reward:          {file: params/learning.yaml, node: arbiter_node, key: in_sight_reward, low: 0.005, high: 0.3, log: true}
  straight_reward:          {file: params/learning.yaml, node: arbiter_node, key: straight_reward, low: 0.01, high: 0.5, log: true}
  centre_fraction:          {file: params/learning.yaml, node: arbiter_node, key: centre_fraction, low: 0.05, high: 0.4}
  lost_penalty:             {file: params/learning.yaml, node: arbiter_node, key: lost_penalty, low: 0.01, high: 0.5, log: true}
  close_distance:           {file: params/learning.yaml, node: arbiter_node, key: close_distance, low: 0.5, high: 3.0}
  negative_speed_gain:      {file: params/learning.yaml, node: arbiter_node, key: negative_speed_gain, low: 0.005, high: 0.5, log: true}
  # The two readings of "rewards faster antibodies" (learning.yaml speed_reading).
  speed_reading:            {file: params/learning.yaml, node: arbiter_node, key: speed_reading, choices: [antibody, measured]}

  # Antigen thresholds (config/params/antigens.yaml; Table I, "selected from ... pre-trials").
  object_distance:        {file: params/antigens.yaml, node: antigen_node, key: object_distance, low: 0.3, high: 1.5}
  average_threshold:      {file: params/antigens.yaml, node: antigen_node, key: average_threshold, low: 0.8, high: 3.0}
  rear_distance:          {file: params/antigens.yaml, node: antigen_node, key: rear_distance, low: 0.15, high: 0.8}
  # "door marker seen": the smallest blob area that counts (Stage reports a one-column blob
  # with area 0, so 0 counts every blob seen).
  marker_min_area:        {file: params/antigens.yaml, node: antigen_node, key: marker_min_area, low: 0, high: 100, type: int}
  # Which rear sonars "blocked behind" (antigen 6) averages (0 and 7 face the sides, 3 and 4
  # straight back).
  rear_sonars:
    file: params/antigens.yaml
    node: antigen_node
    key: rear_sonars
    choices: {all: [0, 1, 2, 3, 4, 5, 6, 7], rear6: [1, 2, 3, 4, 5, 6], rear4: [2, 3, 4, 5], rear2: [3, 4]}

  # Table II speeds (fraction of max_speed) and turns (deg per period, + = left) of
  # config/antibodies.yaml. Left/right pairs stay mirror images (factor 1 for speeds, -1 for
  # turns); "forward fast" stays the fastest forward antibody and "reverse fast" faster than
  # "reverse slow"; types and targets are not searched. Whether a spin also drives forward is
  # speed_6 (the spins' speed: 0 = on the spot).
  speed_0:   {file: antibodies.yaml, table: antibodies, row: 0, field: speed, low: 0.3, high: 1.0}
  speed_1:   {file: antibodies.yaml, table: antibodies, row: 1, field: speed, of: speed_0, low: 0.2, high: 0.9}
  speed_2:   {file: antibodies.yaml, table: antibodies, row: 2, field: speed, of: speed_1, factor: 1}
  speed_3:   {file: antibodies.yaml, table: antibodies, row: 3, field: speed, of: speed_0, low: 0.2, high: 0.9}
  speed_4:   {file: antibodies.yaml, table: antibodies, row: 4, field: speed, low: 0.05, high: 0.5}
  speed_5:   {file: antibodies.yaml, table: antibodies, row: 5, field: speed, of: speed_4, factor: 1}
  speed_6:   {file: antibodies.yaml, table: antibodies, row: 6, field: speed, low: 0.0, high: 0.12}
  speed_7:   {file: antibodies.yaml, table: antibodies, row: 7, field: speed, of: speed_6, factor: 1}
  speed_8:   {file: antibodies.yaml, table: antibodies, row: 8, field: speed, low: 0.02, high: 0.25}
  speed_9:   {file: antibodies.yaml, table: antibodies, row: 9, field: speed, of: speed_8, factor: 1}
  speed_10:  {file: antibodies.yaml, table: antibodies, row: 10, field: speed, low: -0.5, high: -0.1}
  speed_11:  {file: antibodies.yaml, table: antibodies, row: 11, field: speed, of: speed_10, factor: 1}
  speed_12:  {file: antibodies.yaml, table: antibodies, row: 12, field: speed, low: 0.02, high: 0.3}
  speed_14:  {file: antibodies.yaml, table: antibodies, row: 14, field: speed, low: -0.4, high: -0.05}
  speed_13:  {file: antibodies.yaml, table: antibodies, row: 13, field: speed, of: speed_14, low: 1.25, high: 2.5}
  speed_15:  {file: antibodies.yaml, table: antibodies, row: 15, field: speed, of: speed_0, low: 0.2, high: 0.9}
  turn_1:    {file: antibodies.yaml, table: antibodies, row: 1, field: turn_deg, low: -30, high: -5}
  turn_2:    {file: antibodies.yaml, table: antibodies, row: 2, field: turn_deg, of: turn_1, factor: -1}
  turn_4:    {file: antibodies.yaml, table: antibodies, row: 4, field: turn_deg, low: -60, high: -15}
  turn_5:    {file: antibodies.yaml, table: antibodies, row: 5, field: turn_deg, of: turn_4, factor: -1}
  turn_6:    {file: antibodies.yaml, table: antibodies, row: 6, field: turn_deg, low: -90, high: -20}
  turn_7:    {file: antibodies.yaml, table: antibodies, row: 7, field: turn_deg, of: turn_6, factor: -1}
  turn_8:    {file: antibodies.yaml, table: antibodies, row: 8, field: turn_deg, low: -90, high: -30}
  turn_9:    {file: antibodies.yaml, table: antibodies, row: 9, field: turn_deg, of: turn_8, factor: -1}
  turn_10:   {file: antibodies.yaml, table: antibodies, row: 10, field: turn_deg, low: 10, high: 60}
  turn_11:   {file: antibodies.yaml, table: antibodies, row: 11, field: turn_deg, of: turn_10, factor: -1}
  turn_12:   {file: antibodies.yaml, table: antibodies, row: 12, field: turn_deg, low: 15, high: 90}
  track_turn_deg: {file: antibodies.yaml, key: track_turn_deg, low: 10, high: 60}

  # Maze World's layout, within the text's constraints ("doors wide enough for the robot to
  # pass through, but small enough so that very refined movements are required"; obstacles
  # that never block a doorway: the loader's solvability proof refuses a layout that does).
  # Six rooms A-F passed in order stay; Mirror World is regenerated from the result.
  world_scale:    {file: world, key: scale, low: 0.5, high: 1.0}
  obstacle_scale: {file: world, key: obstacle_scale, low: 0.5, high: 1.3}
  # Doorways: wider than the robot (0.33 m), narrower than its turning disc (2 x 0.266 m) plus
  # 0.3 m each side: 1.13 m (test_sim_world holds every shipped world to it).
  doorway_width:  {file: world, key: doorway_width, low: 0.7, high: 1.1}

  # What stands in for real-time running (config/params/sim.yaml; Stage executes every command
  # exactly, so only timing is perturbed: SPEC section 9).
  realtime_standin:     {file: params/sim.yaml, node: sim_node, key: realtime_standin, choices: [none, jitter, timing]}
  command_jitter_ticks: {file: params/sim.yaml, node: sim_node, key: command_jitter_ticks, low: 1, high: 3, type: int}
  sensor_lag_ticks:     {file: params/sim.yaml, node: sim_node, key: sensor_lag_ticks, low: 1, high: 3, type: int}

  # Every T1 = 0 (config/params/network.yaml zero_match; SPEC section 5): the same for S1-S3.
  zero_match:           {file: params/network.yaml, node: arbiter_node, key: zero_match, choices: [lowest, uniform, others]}

# The paper's S1 in Maze World (section VI-D): mean t 277 s (min 152, max 485), mean n_s 45
# (max 127), long stall sequences 8.53 periods with a 19% change rate, reinforcement success
# 48% overall and 46% in stalls, antibody change 66% overall and 78% in stalls. Rates and
# change rates are percentages; `finished` is a fraction (true = 1).
targets:
  t_mean:             {field: t, stat: mean, value: 277, weight: 2}
  t_min:              {field: t, stat: min, value: 152, weight: 0.5}
  t_max:              {field: t, stat: max, value: 485, weight: 0.5}
  stalls_mean:        {field: stalls, stat: mean, value: 45, weight: 2}
  stalls_max:         {field: stalls, stat: max, value: 127, weight: 0.5}
  # the paper's long stall sequences come from its runs with above-mean n_s: pooled_mean_busy
  long_stall_length:  {field: long_stall_sequences.length, stat: pooled_mean_busy, value: 8.53, weight: 2}
  long_stall_change:  {field: long_stall_sequences.change_rate, stat: pooled_mean_busy, value: 19, weight: 2}
  success_overall:    {field: rates.overall.reinforcement_success, stat: mean, value: 48, weight: 1}
  success_stalls:     {field: rates.stalls.reinforcement_success, stat: mean, value: 46, weight: 1}
  change_overall:     {field: rates.overall.change, stat: mean, value: 66, weight: 1}
  change_stalls:      {field: rates.stalls.change, stat: mean, value: 78, weight: 1}
  finished:           {field: finished, stat: mean, value: 1.0, scale: 1.0, weight: 2}

objective:
  missing_error: 1.0          # e_k of a measure with no value (as far off as 100%)
  finish_gate: 0.9            # the paper's S1 finished every run; at least 90% must here
  gate_offset: 10.0           # value of a trial short of the gate: 10 + (1 - mean progress)

search:
  sampler: tpe                # tpe (Optuna's TPESampler) or random
  seed: 2                     # sampler seed: the same command gives the same trial sequence
  startup_trials: 30          # random trials before TPE models the results
  multivariate: true          # TPE models the parameters jointly
  trials: 600                 # default of --trials (finished trials the study holds)
  # Trial 0 takes the base files' values (those of the previous study's adopted trial 366,
  # where they lie in this file's ranges; realtime_standin's base, actuation, is not among its
  # choices and is sampled): the search starts from the last calibration's robot.
  start_at_base: true
  batch: 2                    # trials run at once, their runs sharing the workers (keeps 2
                              # workers busy across the rungs' boundaries)
  prune:
    pruner: median            # Optuna's MedianPruner, or none
    after_runs: [5, 15]       # judge a trial after its first seed (5 runs) and three (15)
    startup_trials: 15        # trials run whole before any is pruned
