# Idiotypic network parameters (paper eqs. 6 and 8; SPEC section 5), a ROS 2 params file.
# `idiotypic run` reads the same file, so the headless and graph runs share these values.
# Types, ranges and choices: src/idiotypic_robot/idiotypic_robot/params/table.py.
arbiter_node:
  ros__parameters:
    system: S3          # S1 (RL only), S2 (simplified network), S3 (full network)
    learning: strong    # strong | weak (SPEC section 6)
    k1: 0.625           # suppression weight (eq. 6)
    b: 80.0             # concentration rate constant (eq. 8)
    k2: 0.05            # death rate (eq. 8), kept low compared to b
    # fixed: Table IV, "Only one fixed idiotope matrix I is used" (the paper's S1-S3).
    # variable: "an initially random variable idiotope" developed during the run (VII-B),
    # rates in idiotope.yaml; with S2 or S3 only (S1 has no network).
    idiotope: fixed
    # Every antibody has zero match to the dominant antigen (every T1 = 0; SPEC section 5,
    # where the text is silent). The same for S1, S2 and S3; the chosen antibody is the
    # stage-1 winner and, the network having nothing to weigh (Tg = 0), the winner.
    # lowest:  the lowest index (antibody 0), np.argmax of all zeros.
    # uniform: a uniform draw among all 16, from a stream of its own of the run seed.
    # others:  stage 1 over the other presenting antigens alone (their 1/4 weights, the
    #          dominant's column left out); uniform when no other presents or that is all 0.
    # lowest for now: the S1 calibration chooses.
    zero_match: lowest
