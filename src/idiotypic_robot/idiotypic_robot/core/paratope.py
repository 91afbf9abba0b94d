"""Initial paratope matrices by eq. 10: uniform in [0.50, 0.75], each row shifted to mean 0.625."""

import numpy as np

from idiotypic_robot.core.tables import N_ANTIBODIES, N_ANTIGENS

LOW, HIGH, TARGET_MEAN = 0.50, 0.75, 0.625


def generate(
    seed: int, low: float = LOW, high: float = HIGH, mean: float = TARGET_MEAN
) -> np.ndarray:
    """A 16 x 8 paratope from `seed`: P[i, j] + delta_i, delta_i = mu_d - mu_i (eq. 10)."""
    return generate_from(np.random.default_rng(seed), low, high, mean)


def generate_from(
    rng: np.random.Generator, low: float = LOW, high: float = HIGH, mean: float = TARGET_MEAN
) -> np.ndarray:
    """An eq. 10 paratope drawn from `rng` (a caller's own generator: the GA's population)."""
    p = rng.uniform(low, high, size=(N_ANTIBODIES, N_ANTIGENS))
    return p + (mean - p.mean(axis=1, keepdims=True))
