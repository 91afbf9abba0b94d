# Reinforcement scoring (paper section V-E; SPEC section 6), a ROS 2 params file for
# arbiter_node. The paper calls the absolute values arbitrary and does not give them: these
# are ours (reconstructed), set in pre-trials (README "Calibration"). Units: reward per metre
# or per unit, added to P[winner, dominant] (eq. 15).
arbiter_node:
  ros__parameters:
    obstacle_gain: 0.5            # per m of increase of the minimum reading (dominant 0-2)
    sector_change_divisor: 4.0    # the obstacle score is divided by this if the min sector changed
    reverse_penalty: 0.05         # extra penalty for reverse antibodies (dominant 0-2; 4: doubled if avg fell)
    enclosed_gain: 0.2            # per m of change of the average reading (dominant 4)
    global_gain: 0.3              # per m of change of the average reading, every case
    move_gain: 0.5                # per m travelled in the half period (dominant 5, 6)
    move_threshold: 0.02          # m, less than this counts as not moving
    no_move_penalty: 0.1          # fixed penalty for not moving (dominant 5, 6)
    fast_speed: 0.5               # speed fraction at or above which an antibody is "fast" (3, 7)
    fast_reward: 0.05             # dominant 3, 7: a fast antibody
    slow_penalty: 0.15            # dominant 3, 7: a slow one
    in_sight_reward: 0.05         # marker seen before and after the action
    straight_reward: 0.1          # ... and now near the image centre and bigger (heading for it)
    centre_fraction: 0.2          # |x - width/2| < this * width counts as "straight at it"
    lost_penalty: 0.1             # lost sight of a marker that was close
    close_area: 150               # px, a marker blob at least this big is "close"
    negative_speed_factor: 0.5    # positive scores of reversing antibodies are multiplied by this
    negative_speed_penalty: 0.05  # and this is subtracted from every reversing antibody's score
    collision_penalty: 0.3        # the robot is stalled when scored (any dominant but 5, 6)
    off_course_penalty: 0.08      # marker in sight before and after, but not centred and nearer
