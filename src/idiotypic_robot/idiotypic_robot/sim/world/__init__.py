"""The world and its files: the world model, loading and writing world files, mirroring,
scaling, the solvability proof, generated worlds and the numbers the docs show.

- model.py: a world's parts as frozen dataclasses and the geometry derived from them;
- files.py: load and validate world files (format in worlds/README.md), and write them;
  scale.py: the files' `scale` and `obstacle_scale` keys;
- mirror.py: the reflected world; make_mirror.py: `python -m
  idiotypic_robot.sim.world.make_mirror IN OUT` writes a mirror image;
- planning.py: the grid search that proves a world solvable; solvability.py: that proof,
  cached per world-file content (sim/derived.py);
- generator.py and layout.py: generated worlds (`idiotypic world generate`);
- doc.py: a world's numbers and layout sketch for worlds/README.md.
"""
