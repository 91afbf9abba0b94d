# Parameter search (paper VI-B, Figs. 3-4): S2 and S3 for k1 = 0.0..1.0, S3 with b = 8, 80, 800
# (S2 does not use b), 6 runs each on P1 in Maze World; S1 30 runs for its 95% interval.
name: k1-sweep
description: mean S and idiotypic difference rate against k1 (Figs. 3 and 4)
phi: null
defaults:
  world: maze.yaml
  paratopes: [P1]
  seeds: 6
  k2: 0.05
  weak: false
  k1: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
groups:
  - {id: S1, system: S1, seeds: 30, k1: 0.625, b: 80.0}
  - {id: S2, system: S2, b: 80.0}
  - {id: S3, system: S3, b: [8.0, 80.0, 800.0]}
report: [k1-sweep, summary]
