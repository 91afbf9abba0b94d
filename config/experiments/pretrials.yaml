# Pre-trials (paper VI-A; issue "Calibration"): S1 with strong learning on P1-P5, 2 seeds each,
# in Maze World. They calibrate the task (every run must finish, mean t in 120-600 s, mean
# n_s >= 5) and measure phi = mean t / mean n_s (eq. 17); `idiotypic report` prints the phi
# these runs give, which is copied into config/score.yaml (README "Calibration").
name: pretrials
description: S1 x P1-P5 x 2 seeds in Maze World (calibration and phi)
phi: null
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [1, 2]
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S1, system: S1}
report: [summary]
