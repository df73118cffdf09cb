"""acas_dqn_ros: ament_python package, installable with pip or built by colcon.

Besides the Python package it installs what `ros2 run` and `ros2 launch` look for: the
ament index marker, package.xml, the executables under lib/acas_dqn_ros, the launch file,
and the parameter and scenario YAML of the repository's config/ folder.
"""
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

package_name = "acas_dqn_ros"
here = Path(__file__).resolve().parent
executables = ["advisory_node", "intruder_sim", "ownship_dynamics", "encounter_monitor", "sim_clock"]

config = "../config" if (here.parent / "config").is_dir() else "config"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={package_name: ["weights/*.pt", "weights/*.npz", "weights/*.onnx", "weights/*.nnet", "weights/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/launch", ["launch/encounter.launch.py"]),
        (f"share/{package_name}/config", [f"{config}/params.yaml"]),
        (f"share/{package_name}/config/scenarios", sorted(glob(f"{config}/scenarios/*.yaml"))),
        # ros2 run looks in lib/<package>; pip ignores setup.cfg's install_scripts, so the
        # executables travel as data files (they keep their executable bit).
        (f"lib/{package_name}", [f"scripts/{exe}" for exe in executables]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="acas-dqn developers",
    maintainer_email="acas-dqn@example.com",
    description="Learned airborne collision avoidance (DQN advisories) for ROS 2 Jazzy",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"{exe} = {package_name}.nodes.{exe}:main" for exe in executables] + [
            "acas-sim = acas_dqn_ros.tools.sim:main",
            "acas-echo = acas_dqn_ros.tools.echo:main",
            "acas-bench-ros = acas_dqn_ros.tools.bench_ros:main",
        ],
    },
)
