# The adopted S1 on the evaluation seeds (issue 25's acceptance): the 30 Maze World runs of
# main.yaml's S1 group (P1-P5 x seeds 10-15, 1200 s), without their Mirror World runs. Its
# seeds are disjoint from every calibration study's (config/calibration/: 100-105).
name: s1-eval
description: the adopted S1 on the evaluation seeds, 30 Maze runs (main's S1 group, no mirror)
phi: null            # from config/score.yaml (pre-trials)
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [10, 11, 12, 13, 14, 15]
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S1, system: S1}
report: [summary]
