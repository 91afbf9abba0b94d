"""Idiotypic immune-network behaviour arbitration for a simulated Pioneer P3DX.

Sub-packages, one concern each, from the bottom layer up (.importlinter checks that each
imports only those below it):
- params: every parameter's type, range and choices, and the one params-file reader
- core: antigens, antibodies/behaviours, the idiotypic network, learning (plain numpy)
- sim: the pymunk world, robot and sensors (plain Python)
- headless: the in-process control loop and run metrics
- topics: what the graph's processes share without ROS (tick clock, yaw, the run summary)
- bag: MCAP recording, reading, replay and reports; experiments: protocols, statistics, report
- nodes: thin ROS 2 nodes translating messages to and from the core
- cli: the `idiotypic` command; docs: the generated parts of the README and docs/ pages
errors, paths, discovery and lifetime are below them all.
"""

from idiotypic_robot.lifetime import arm_from_environment as _arm

_arm()  # first thing in a child its parent could not arm before exec (lifetime.PARENT_ENV)
