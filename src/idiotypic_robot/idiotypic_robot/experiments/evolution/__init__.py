"""`idiotypic evolve`: starting paratopes evolved by a genetic algorithm (paper VII-B).

plan (the evolution file), ga (selection, crossover, mutation, elitism), search (the
generations, their runs on the experiment executor, checkpoints and resume), output (OUT/).
"""
