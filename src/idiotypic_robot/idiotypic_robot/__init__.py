"""Idiotypic immune-network behaviour arbitration for a simulated Pioneer P3DX.

Sub-packages, one concern each:
- core: antigens, antibodies/behaviours, the idiotypic network, learning (plain numpy)
- sim: the pymunk world, robot and sensors (plain Python)
- headless: the in-process control loop and run metrics
- nodes: thin ROS 2 nodes translating messages to and from the core
- bag: MCAP recording, reading, replay and reports
- experiments: the paper's protocols, statistics and report
- cli: the `idiotypic` command
"""
