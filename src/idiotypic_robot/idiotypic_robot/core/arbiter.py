"""The arbiter's state machine: select at each arbitration point, score half a period later.

Shared by the headless loop and arbiter_node so both make exactly the same decisions.
"""

from dataclasses import dataclass

import numpy as np

from idiotypic_robot.core.behaviours import command
from idiotypic_robot.core.idiotope import VARIABLE, IdiotopeRates, update_idiotope
from idiotypic_robot.core.learning import RewardParams, score
from idiotypic_robot.core.network import (
    NetworkParams,
    Selection,
    reinforce,
    select,
    zero_match_rng,
)
from idiotypic_robot.core.sensing import SensorSummary
from idiotypic_robot.core.tables import N_ANTIBODIES, AntibodyTable


@dataclass(frozen=True, slots=True)
class Decision:
    selection: Selection
    linear: float  # m/s
    angular: float  # rad/s


class Arbiter:
    """Holds P, C and I across a run; `arbitrate` then `learn` once per period.

    With `params.idiotope` variable, `learn` also develops the idiotope (core.idiotope) at
    `idiotope_rates` (default config/params/idiotope.yaml); a fixed idiotope never changes.
    `seed` (the run's) keys the zero-match draws' stream (core.network.zero_match_rng), so
    runs of one seed draw alike, headless and graph.
    """

    def __init__(
        self,
        paratope: np.ndarray,
        idiotope: np.ndarray,
        params: NetworkParams,
        rewards: RewardParams,
        table: AntibodyTable,
        idiotope_rates: IdiotopeRates | None = None,
        seed: int = 0,
    ) -> None:
        self.paratope = np.array(paratope, dtype=float)
        self.idiotope = idiotope
        self.idiotope_rates: IdiotopeRates | None = None
        if params.idiotope == VARIABLE:
            self.idiotope = np.array(idiotope, dtype=float)
            self.idiotope_rates = idiotope_rates or IdiotopeRates.from_yaml()
        self.params = params
        self.rewards = rewards
        self.table = table
        self.concentrations = np.ones(N_ANTIBODIES)
        self._pending: tuple[Selection, SensorSummary] | None = None
        self.zero_match_rng = zero_match_rng(seed)

    def arbitrate(self, summary: SensorSummary, flags: np.ndarray, dominant: int) -> Decision:
        selection = select(
            self.paratope, self.idiotope, flags, dominant, self.concentrations, self.params,
            self.zero_match_rng,
        )
        self.concentrations = selection.concentrations
        self._pending = (selection, summary)
        linear, angular = command(selection.winner, summary, self.table)
        return Decision(selection, linear, angular)

    @property
    def pending(self) -> Selection | None:
        return self._pending[0] if self._pending else None

    def learn(self, after: SensorSummary) -> float | None:
        """Score the last action (eq. 15); None if nothing awaits scoring."""
        if self._pending is None:
            return None
        selection, before = self._pending
        self._pending = None
        antibody = self.table.antibodies[selection.winner]
        reward = score(selection.dominant, antibody, before, after, self.rewards,
                       self.table.max_speed, weak=self.params.weak)
        self.paratope, self.concentrations = reinforce(
            self.paratope, selection, reward, self.params.system
        )
        if self.idiotope_rates is not None:
            self.idiotope = update_idiotope(self.idiotope, selection.winner, selection.dominant,
                                            reward, self.idiotope_rates)
        return reward
