# Pre-trials (paper VI-A): all three systems in Maze World, to measure phi = mean t / mean n_s
# (eq. 17). Their own S uses the paper's 9.08 only as a placeholder; `idiotypic report` prints
# the phi these runs give, to be copied into config/score.yaml (or use
# `phi: {from_results: results/pretrials}` in a protocol).
name: pretrials
description: S1, S2, S3 x P1-P5 x 2 seeds in Maze World to measure phi
phi: 9.08
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [100, 101]
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S1, system: S1}
  - {id: S2, system: S2}
  - {id: S3, system: S3}
report: [summary]
