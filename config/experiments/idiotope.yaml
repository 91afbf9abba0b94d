# Variable idiotope (S4; paper VII-B): "whether similar results can be obtained when an
# initially random variable idiotope is used". S3 with Table IV's fixed idiotope against S3
# with a variable idiotope (random start, rates in config/params/idiotope.yaml), 30 untrained
# Maze runs each, paired by paratope and seed (the same P and simulator noise seed; the
# variable idiotope's start is drawn from its own stream of that seed). Fixed beforehand:
# Maze World, P1-P5 x seeds 10-15 (the main comparison's evaluation seeds), nothing tuned.
name: idiotope
description: S3 fixed idiotope (Table IV) vs S3 variable idiotope (VII-B), 30 paired Maze runs
phi: null            # from config/score.yaml (pre-trials)
defaults:
  world: maze.yaml
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [10, 11, 12, 13, 14, 15]
  system: S3
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S3, label: S3 fixed, idiotope: fixed}
  - {id: S3-variable, label: S3 variable, idiotope: variable}
report: [idiotope, summary]
