# Weak learning (paper VI-D, Tables XIII-XIV): S1 vs S3 with the weak scheme, k1 0.800, b 80,
# 30 untrained Maze runs each. S3-weak is also compared with strong-learning S1 of `main`.
name: weak
description: S1 vs S3 with weak reinforcement learning
phi: null
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: 6
  k1: 0.800
  b: 80.0
  k2: 0.05
  weak: true
groups:
  - {id: S1-weak, system: S1}
  - {id: S3-weak, system: S3}
report: [weak, summary]
