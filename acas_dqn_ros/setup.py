from glob import glob

from setuptools import find_packages, setup

package_name = "acas_dqn_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["weights/*.pt", "weights/*.onnx", "weights/*.nnet", "weights/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="acas-dqn developers",
    maintainer_email="acas-dqn@example.com",
    description="Learned airborne collision avoidance (DQN advisories) for ROS 2 Jazzy",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
