"""Discovery stays on this machine and is quick: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and
the project's Fast DDS profile (config/fastdds.xml: a participant announces itself every
0.1 s, not every 3 s), each unless set.

The project's rule for every process that starts a ROS node (nodes, launcher, demo, bag play,
topic tools and their daemon); this module is the one place that applies it.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

from idiotypic_robot.paths import share_dir

DISCOVERY_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LOCAL_RANGE = "LOCALHOST"
PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x reads its default profile here
PROFILE_FILE = "fastdds.xml"  # under config/


def default_discovery_range(env: MutableMapping[str, str] | None = None) -> None:
    """Set LOCALHOST and the project's Fast DDS profile in `env` (default os.environ) unless
    the user chose a range or a profiles file (an empty value counts as unset)."""
    target = os.environ if env is None else env
    if not target.get(DISCOVERY_ENV):
        target[DISCOVERY_ENV] = LOCAL_RANGE
    if not target.get(PROFILES_ENV):
        profile = share_dir() / "config" / PROFILE_FILE
        if profile.is_file():
            target[PROFILES_ENV] = str(profile)
