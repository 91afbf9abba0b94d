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
