# Evolved starting paratopes (issue 13 part 3; paper VII-B: "integrating the AIS system with a
# genetic algorithm that will run in highly accelerated simulations, evolving a strong set of
# base rules to initialize the real robot").
#
#   idiotypic evolve config/evolution/paratopes.yaml --out results/evolve --workers 2
#
# An individual is a 16 x 8 starting paratope (rows antibodies, columns antigens, entries in
# [0, 1]); its fitness is the mean score S = (phi n_s + t) / 2 (eq. 16, phi from
# config/score.yaml, lower is better) of one run per training world x seed, each starting from
# that matrix and learning as usual. A run that hits the timeout counts with t = the timeout.
# Every key below is required (but training.timeout) and checked; generations may change on
# --resume (to extend an evolution), nothing else may.
name: paratopes
description: S3 in Maze World, seeds 200-203; 16 individuals x 15 generations
training:
  system: S3
  worlds: [maze.yaml]              # files under worlds/ or paths; Mirror World is held out
  seeds: [200, 201, 202, 203]      # disjoint from pre-trials 1-2, calibration 100-103 and
                                   # every protocol's seeds (checked)
  timeout: null                    # simulated s per run; null: config/params/control.yaml
ga:
  seed: 1                          # the GA's generator: the same file gives the same evolution
  population: 16                   # individuals per generation (>= 2)
  generations: 15                  # default of --generations (16 + 14 x 14 new individuals:
                                   # about 15 min on 2 workers at `python -m benchmarks
                                   # evolve`'s 13.7 evaluations/min)
  include: [P1, P2, P3, P4, P5]    # paratopes in the first generation ([] = none); the rest
                                   # are eq. 10 matrices drawn from the GA's generator
  elites: 2                        # best individuals copied unchanged (not run again)
  tournament: 3                    # individuals drawn (without replacement) per parent
  crossover: uniform               # uniform (each entry) or rows (each antibody's whole row)
  crossover_rate: 0.9              # probability a child is a crossover, else a parent's copy
  mutation_rate: 0.1               # probability of each of the 128 entries mutating
  mutation_sigma: 0.05             # standard deviation of a mutation step (clipped to [0, 1])
