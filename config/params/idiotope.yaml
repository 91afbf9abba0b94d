# The variable idiotope (S4; `idiotope: variable` in network.yaml), a ROS 2 params file for
# arbiter_node. Read by core/idiotope.py; ranges in params/table.py (IDIOTOPE).
#
# The paper's sentence (section VII-B): "The next step to this research is therefore to
# investigate whether similar results can be obtained when an initially random variable
# idiotope is used. The variable matrix would develop by incrementing antibody-antigen
# combinations that produce a high rate of negative reinforcement learning scores".
#
# Our reading: the (antibody, antigen) combination is the (winner, dominant antigen) pair whose
# paratope element eq. 15 has just scored. "Incrementing" a combination moves its idiotope
# element towards "disallowed" (1.00; "The positive values indicate the level of confidence
# that the combination is poor in some way", V-C) when that score was negative; otherwise the
# element decays, so only a *high rate* of negative scores keeps it high, not one bad score
# long ago. With the two rates equal (lambda), the element before the row is renormalised is
# an exponential moving average of "this pair scored negative": its rate of negative scores
# over about the last 1 / lambda scorings. The winner's row is then divided by its sum ("the
# sum of elements for each antibody (across all antigens) is set to 1.00", V-C).
# The start: elements uniform in [0, 1) ("Numbers in the range 0.00 to 1.00 are possible"),
# rows normalised, drawn from a random stream of its own derived from the run seed.
#
# Values chosen before any variable-idiotope run was made (none were tuned on results): equal
# rates, lambda = 0.1, a memory of about 10 scorings of a pair (a Maze run scores ~1200).
arbiter_node:
  ros__parameters:
    # "incrementing antibody-antigen combinations that produce ... negative reinforcement
    # learning scores": after r_f < 0, I[w, d] += idiotope_increment * (1 - I[w, d])
    idiotope_increment: 0.1
    # "a high rate of negative ... scores": after r_f >= 0, I[w, d] -= idiotope_decay * I[w, d]
    idiotope_decay: 0.1
