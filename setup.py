"""ament_python package moea_planner (also installable with plain pip)."""
from glob import glob

from setuptools import find_packages, setup

package_name = "moea_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "benchmarks", "benchmarks.*"]),
    package_data={"moea_planner": ["data/*", "data/*/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "shapely>=2.0",
        "matplotlib>=3.6",
        "pyyaml>=6",
        "pillow>=9",
    ],
    extras_require={
        "test": ["pytest>=7", "hypothesis>=6"],
        # moocore: hypervolume and the reference non-dominated filter of the benchmarks.
        "bench": ["pymoo>=0.6.1", "moocore>=0.1.4"],
    },
    python_requires=">=3.10",
    zip_safe=True,
    maintainer="moea_planner maintainers",
    maintainer_email="maintainers@moea-planner.invalid",
    description="Multi-objective evolutionary path planner returning the Pareto set of paths.",
    license="Apache-2.0",
    # The one way `planner_node` is installed: a console script, which setup.cfg sends to
    # lib/moea_planner/ (where `ros2 run` looks) under colcon; a pip install puts it in bin/
    # and scripts/bootstrap_ros.sh links it into the venv's lib/moea_planner/.
    entry_points={
        "console_scripts": [
            "moea_plan = moea_planner.cli:main",
            "planner_node = moea_planner.ros.node:main",
        ],
    },
)
