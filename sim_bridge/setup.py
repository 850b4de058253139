from setuptools import find_packages, setup

package_name = "sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PACTS team",
    maintainer_email="pacts@example.com",
    description="Simulators, scripted experts, predicate oracles and the ROS bridge node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["sim_bridge_node = sim_bridge.bridge_node:main"],
        "pacts.commands": ["record-demos = sim_bridge.record:register"],
        "rclpy_components": ["SimBridgeNode = sim_bridge.bridge_node:SimBridgeNode"],
    },
)
