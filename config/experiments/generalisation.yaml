# Generalisation (beyond the paper, its VII-B: "testing taking place using a wide variety of
# environments"): S1, S2, S3 in 20 generated worlds (world seeds 1-20, the generator's defaults
# of config/world_generator.yaml) x P1-P5, run seed 10. Fixed before any result was seen.
name: generalisation
description: S1 vs S2 vs S3 over 20 generated worlds x P1-P5 (run seed 10), per world and pooled
phi: null            # from config/score.yaml (pre-trials)
defaults:
  world:
    generate:
      seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
  paratopes: [P1, P2, P3, P4, P5]
  seeds: [10]        # an evaluation seed (main's first), disjoint from pre-trials and calibration
  k1: 0.625
  b: 80.0
  k2: 0.05
  weak: false
groups:
  - {id: S1, system: S1}
  - {id: S2, system: S2}
  - {id: S3, system: S3}
report: [generalisation, summary]
