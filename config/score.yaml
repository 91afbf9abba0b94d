# Task score S = (phi n_s + t) / 2 (paper eq. 16) and the good/bad run thresholds.
# phi = mean t / mean n_s over the pre-trials (eq. 17). The paper's value was 9.08; ours is
# measured in our own pre-trials (README "Calibration", `idiotypic experiment pretrials`):
# S1, S2, S3 x P1-P5 x seeds 1-2 with the calibrated values (stage-2.0.1, trial 366 of the S1
# calibration): mean t 618.02 s, mean n_s 92.03, 28 of 30 runs finished.
phi: 6.72
good_score: 200.0   # S below this is a good run
bad_score: 400.0    # S above this is a bad run
