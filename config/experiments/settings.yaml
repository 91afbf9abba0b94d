# Experiment-wide parameters of `idiotypic experiment` and `idiotypic report` (not a protocol).
score_file: score.yaml        # under config/: phi (pre-trials, eq. 17; used when a protocol has
                              # `phi: null`), good_score and bad_score (good S < it, bad S > it)
levels: [0.95, 0.99]          # one-tailed t-test significance levels reported
t_test: welch                 # welch (unequal variances) or student (pooled variance)
drop_keys: [trajectory, selections]   # run-summary keys not stored unless --keep-trajectories
scheduler_timeout_s: 5.0      # s, connecting to a Dask scheduler before giving up (exit 2)
stable_b_range: [40.0, 160.0] # the "stable" b region pooled in Fig. 6
