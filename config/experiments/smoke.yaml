# A few short runs exercising every path (S1-S3, a Mirror run from a Maze run's matrix).
name: smoke
description: tiny protocol for tests and benchmarks (short timeout, runs need not finish)
phi: 9.08            # fixed: the smoke runs are too short to be pre-trials
defaults:
  world: maze.yaml
  paratopes: [P1]
  seeds: 2
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
  timeout: 20.0
groups:
  - {id: S1, system: S1, mirror: mirror.yaml}
  - {id: S3, system: S3, mirror: mirror.yaml}
  - {id: S2, system: S2, seeds: 1}
report: [summary, main]
