# Task score S = (phi n_s + t) / 2 (paper eq. 16) and the good/bad run thresholds.
# phi = mean t / mean n_s over the pre-trials (eq. 17). The paper's value was 9.08; ours is
# measured in our own pre-trials (docs/calibration.md, `idiotypic experiment pretrials`):
# S1, S2, S3 x P1-P5 x seeds 1-2 with the shipped values (profile stage-2.0.1 on Stage's
# raster, trial 366 of the first S1 calibration; the raster study adopted nothing, issue 25):
# mean t 613.46 s, mean n_s 120.17, 27 of 30 runs finished (2026-12-24). Until then 6.72, on
# the exact-geometry contacts (docs/paper-results was made with it).
phi: 5.11
good_score: 200.0   # S below this is a good run
bad_score: 400.0    # S above this is a bad run
