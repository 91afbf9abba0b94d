"""The network parameters file (config/params/network.yaml) read into NetworkParams."""

from pathlib import Path

from idiotypic_robot.core.network import NetworkParams
from idiotypic_robot.params import table

LEARNING_SCHEMES = table.LEARNING_SCHEMES


def network_params(
    path: str | Path | None = None,
    *,
    system: str | None = None,
    k1: float | None = None,
    b: float | None = None,
    k2: float | None = None,
    weak: bool | None = None,
    idiotope: str | None = None,
    zero_match: str | None = None,
) -> NetworkParams:
    """Values from the params file (keys it lacks: the project's network.yaml), overridden by
    whichever arguments are not None (`weak` only when true)."""
    values = table.NETWORK.load(path, partial=True, system=system, k1=k1, b=b, k2=k2,
                                learning="weak" if weak else None, idiotope=idiotope,
                                zero_match=zero_match)
    return NetworkParams(system=values["system"], k1=values["k1"], b=values["b"],
                         k2=values["k2"], weak=values["learning"] == "weak",
                         idiotope=values["idiotope"], zero_match=values["zero_match"])
