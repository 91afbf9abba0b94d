# The best evolved starting paratope against the paper's P1-P5 (issue 13 part 3), S3, on the
# held evaluation seeds 10-15 in Maze World (the training world, other seeds) and Mirror World
# (a world not used in training; every run here starts fresh, none from a Maze run's matrix).
# `evolved` is config/paratope/evolved.csv, the best.csv of
#   idiotypic evolve config/evolution/paratopes.yaml --out results/evolve --workers 2
# (training: S3, Maze World, seeds 200-203; docs/beyond/evolved-paratopes.md).
#   idiotypic experiment evolved --out results/evolved --workers 2 && idiotypic report results/evolved
name: evolved
description: evolved starting paratope vs P1-P5, S3, seeds 10-15, Maze World and Mirror World
phi: null            # from config/score.yaml (pre-trials), as the main protocol
defaults:
  system: S3
  seeds: [10, 11, 12, 13, 14, 15]   # the main protocol's evaluation seeds, never trained on
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:   # labels name the world too: the report groups runs by label
  - {id: maze-evolved, label: evolved Maze, world: maze.yaml, paratopes: [evolved]}
  - {id: maze-paper, label: P1-P5 Maze, world: maze.yaml, paratopes: [P1, P2, P3, P4, P5]}
  - {id: mirror-evolved, label: evolved Mirror, world: mirror.yaml, paratopes: [evolved]}
  - {id: mirror-paper, label: P1-P5 Mirror, world: mirror.yaml, paratopes: [P1, P2, P3, P4, P5]}
report: [summary, evolved]
