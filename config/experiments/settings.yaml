# Experiment-wide parameters of `idiotypic experiment` and `idiotypic report` (not a protocol).
phi_file: params/score.yaml   # under config/: phi from the pre-trials (eq. 17), when a protocol has no `phi`
phi_key: phi                  # top-level key, or a key under <node>: {ros__parameters: ...}
good_below: 200.0             # a run is "good" when S < this (paper VI-D)
bad_above: 400.0              # a run is "bad" when S > this
levels: [0.95, 0.99]          # one-tailed t-test significance levels reported
t_test: welch                 # welch (unequal variances) or student (pooled variance)
drop_keys: [trajectory, selections]   # run-summary keys not stored unless --keep-trajectories
scheduler_timeout_s: 10.0     # s, connecting to a Dask scheduler before giving up (exit 2)
stable_b_range: [40.0, 160.0] # the "stable" b region pooled in Fig. 6
max_crash_retries: 1          # a run whose worker process dies is resubmitted this many times
