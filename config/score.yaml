# Task score S = (phi n_s + t) / 2 (paper eq. 16) and the good/bad run thresholds.
# phi = mean t / mean n_s over the pre-trials (eq. 17). The paper's value was 9.08; ours is
# measured in our own pre-trials (README "Calibration", `idiotypic experiment pretrials`).
phi: 13.04
good_score: 200.0   # S below this is a good run
bad_score: 400.0    # S above this is a bad run
