# Main comparison (paper VI-D, Tables VII-X, Fig. 7): S1, S2, S3 x 30 runs in Maze World
# (6 seeds x P1-P5), then each run again in Mirror World from that run's final paratope.
name: main
description: S1 vs S2 vs S3, 30 Maze runs each, each followed by a Mirror run (trained robot)
phi: null            # from config/score.yaml (pre-trials)
defaults:
  world: maze.yaml
  mirror: mirror.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [10, 11, 12, 13, 14, 15]   # disjoint from the pre-trials (1, 2)
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S1, system: S1}
  - {id: S2, system: S2}
  - {id: S3, system: S3}
report: [main, summary]
