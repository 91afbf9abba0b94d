"""ament_python package that also installs with pip (console scripts land in the venv's bin)."""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "idiotypic_robot"
HERE = Path(__file__).parent


def tree(folder: str) -> list[tuple[str, list[str]]]:
    """data_files entries installing `folder` under share/<package>/, keeping sub-folders."""
    entries: dict[str, list[str]] = {}
    for path in sorted((HERE / folder).rglob("*")):
        if path.is_file():
            rel = path.relative_to(HERE)
            entries.setdefault(str(Path("share", PACKAGE, rel.parent)), []).append(str(rel))
    return sorted(entries.items())


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # the C sources, compiled on first use: the ray kernels and Stage's raster walks
    package_data={f"{PACKAGE}.sim.sensors": ["*.c"], f"{PACKAGE}.sim.contacts": ["*.c"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *tree("config"),
        *tree("worlds"),
        *tree("launch"),  # idiotypic.launch.py for `ros2 launch idiotypic_robot`
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Idiotypic immune-network behaviour arbitration for a simulated Pioneer P3DX",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "idiotypic = idiotypic_robot.cli.main:main",
            "sim_node = idiotypic_robot.nodes.sim_node:main",
            "antigen_node = idiotypic_robot.nodes.antigen_node:main",
            "arbiter_node = idiotypic_robot.nodes.arbiter_node:main",
            "recorder_node = idiotypic_robot.nodes.recorder_node:main",
            "foxglove_node = idiotypic_robot.nodes.foxglove_node:main",
        ],
    },
)
