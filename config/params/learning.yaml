# Calibrated by `idiotypic calibrate paper-s1 --out results/calibration-s1 --trials 512`: trial-0366 of study results/calibration-s1/study.db (plan 80aa0cc6ff0741c6), distance 0.5372.
# The base file follows with the calibrated values in place.
# Reinforcement scoring (paper section V-E; SPEC section 6), a ROS 2 params file for
# arbiter_node. "Note that the absolute values of the scoring parameters are not presented as
# they are somewhat arbitrary": the values are ours (reconstructed), free parameters of the
# S1 calibration. Each key quotes the sentence of the paper it implements. The action is
# scored "approximately half a second after acting ... by re-reading the sensor values":
# distances below are measured from odometry, laser and camera; the speed that "faster
# antibodies" is judged by is set by speed_reading (last key). Scores are added to P[winner, dominant] (eq. 15).
arbiter_node:
  ros__parameters:
    # -- dominant 0, 1, 2 (obstacle) -------------------------------------------------------
    # "the learning algorithm provides linear rewards for an increase in the distance between
    # the robot and the obstacle and linear penalties for a decrease" (per m of change of the
    # minimum laser reading)
    obstacle_gain: 0.200116
    # "if the sector producing the minimum reading changes ... the scores are reduced by a
    # factor of 4"
    sector_change_divisor: 4.0
    # "Reverse antibodies are awarded an additional penalty since reversing away from
    # obstacles does not contribute to the overall goal"
    obstacle_reverse_penalty: 0.0847508

    # -- dominant 4 (enclosed) -------------------------------------------------------------
    # "the algorithm scores in a linear fashion, rewarding an increase in average laser
    # reading and penalizing a decrease" (per m of change of the average reading)
    enclosed_gain: 0.242319
    # "reverse antibodies that have reduced the average reading are penalized further to
    # discourage their general use"
    enclosed_reverse_penalty: 0.0114124

    # -- every dominant antigen ------------------------------------------------------------
    # "The change in average reading is hence also used as a global assessment metric for all
    # cases, regardless of the dominant antigen" (per m)
    global_gain: 0.0313702

    # -- dominant 5, 6 (stalled, blocked behind) -------------------------------------------
    # "assessment is based on the distance traveled in the half second between reading the
    # sensors and scoring. This scheme provides linear rewards for movement" (per m of
    # odometry displacement)
    move_gain: 0.275753
    # "... and a fixed penalty for failing to move": the robot moved when its odometry
    # displacement exceeds this (m)
    move_threshold: 0.0348623
    # "... and a fixed penalty for failing to move"
    no_move_penalty: 0.0782652

    # -- dominant 3, 7 (open space, door marker seen); the weak scheme uses this for all ----
    # "The reward and penalty increments coded are ratio orientated e.g. the robot is rewarded
    # more when it travels fast than when it travels slow"; "rewards faster antibodies": an
    # action is fast when its speed (see speed_reading), as a ratio of M, is at
    # least this
    fast_speed: 0.299901
    # "rewards faster antibodies": reward = fast_reward x speed ratio (fast ones only)
    fast_reward: 0.0298059
    # "Slower antibodies receive a small penalty": the penalty is this fraction (< 1, checked)
    # of the smallest fast reward, fast_reward x fast_speed
    slow_penalty_fraction: 0.290976
    # "antibodies that keep the door marker in sight are rewarded further" (marker seen at
    # both readings)
    in_sight_reward: 0.0129953
    # "the score is even greater for those moving directly toward it" (marker nearer at the
    # second reading and centred in the image)
    straight_reward: 0.47834
    # "moving directly toward it": |blob x - width/2| below this fraction of the image width
    centre_fraction: 0.0938106
    # "antibodies close to a door marker that then lose sight of it are penalized"
    lost_penalty: 0.0492898
    # "close to a door marker": the marker's blob range (m) at the first reading is at most
    # this (1.4 m: where a 0.25 m marker's blob reaches about 150 px)
    close_distance: 2.3376
    # "Again, r_f is reduced for negative speeds": reduced by this x the backward
    # speed ratio
    negative_speed_gain: 0.17312

    # -- which speed "faster antibodies" means (dominant 3/7, and the weak scheme) ------------
    # "rewards faster antibodies ... Slower antibodies receive a small penalty ... r_f is
    # reduced for negative speeds": the text admits two readings. measured = the forward
    # speed odometry shows between the two readings; antibody = the antibody's own signed
    # speed of Table II (config/antibodies.yaml), which is what "faster antibodies" names.
    # Chosen on S1 alone by the calibration (README "Calibration").
    speed_reading: antibody
