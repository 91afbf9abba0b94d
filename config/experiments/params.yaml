# Other parameters (paper VI-D, Tables XI-XII): S3 at (k1, b) = (0.600, 60) and (0.585, 100),
# 30 untrained Maze runs each. Compared with S1/S3 of `main` when its results are also given
# to `idiotypic report`.
name: params
description: S3 with (0.600, 60) and (0.585, 100) in Maze World
phi: null
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: 6
  k2: 0.05
  weak: false
groups:
  - {id: S3-k0.600-b60, system: S3, k1: 0.600, b: 60.0}
  - {id: S3-k0.585-b100, system: S3, k1: 0.585, b: 100.0}
report: [params, summary]
