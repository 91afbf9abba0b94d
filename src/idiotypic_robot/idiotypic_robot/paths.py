"""Where the project's data lives: a source checkout, or share/idiotypic_robot when installed."""

import os
from functools import cache
from pathlib import Path

PACKAGE = "idiotypic_robot"


@cache
def share_dir() -> Path:
    """Folder holding `config/` and `worlds/`.

    Order: $IDIOTYPIC_ROBOT_SHARE, the source checkout this module sits in, the ament index.
    """
    env = os.environ.get("IDIOTYPIC_ROBOT_SHARE")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[3]
    if (checkout / "config").is_dir() and (checkout / "worlds").is_dir():
        return checkout
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(PACKAGE))


def config_path(*parts: str) -> Path:
    return share_dir().joinpath("config", *parts)


def world_path(*parts: str) -> Path:
    return share_dir().joinpath("worlds", *parts)
