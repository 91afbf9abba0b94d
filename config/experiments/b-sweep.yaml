# Detailed search (paper VI-C, Figs. 5-6): S3 for 11 values of b x k1 in 0.45..0.65, 6 runs
# each on P1 in Maze World.
name: b-sweep
description: mean S against b per k1 (Fig. 5) and against k1 for 40 <= b <= 160 (Fig. 6)
phi: null
defaults:
  world: maze.yaml
  paratopes: [P1]
  seeds: 6
  k2: 0.05
  weak: false
groups:
  - id: S3
    system: S3
    k1: [0.45, 0.50, 0.55, 0.60, 0.65]
    b: [8.0, 15.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 160.0, 200.0, 800.0]
report: [b-sweep, summary]
