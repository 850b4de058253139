from glob import glob

from setuptools import find_packages, setup

package_name = "pacts_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.yaml")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        # The domains and the shipped skill checkpoints live at the repository root.
        *[("share/" + package_name + "/" + d[3:], glob(d + "/*.*"))
          for d in glob("../pddl/*") + glob("../models/*/*")],
    ],
    # rclpy and the message packages come from ROS (apt, or the ros-jazzy-* wheels of
    # requirements.txt); robosuite (optional, robosuite envs) from requirements.txt.
    install_requires=[
        "pacts_core",
        "ros2_verbs",
        "numpy>=2.0,<3",
        "pyyaml>=6",
        "rerun-sdk>=0.41",
    ],
    zip_safe=True,
    maintainer="PACTS team",
    maintainer_email="pacts@example.com",
    description="ROS 2 nodes (skill, planner, lifecycle manager, component container), launch "
                "files, config, and the demo and compose-eval clients.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "skill_node = pacts_ros.nodes.skill_node:main",
            "planner_node = pacts_ros.nodes.planner_node:main",
            "sim_bridge_node = pacts_ros.nodes.sim_bridge_node:main",
            "component_container = pacts_ros.nodes.component_container:main",
            "lifecycle_manager = pacts_ros.nodes.lifecycle_manager:main",
            "pacts-demo = pacts_ros.demo:main",
        ],
        "pacts.commands": ["compose-eval = pacts_ros.compose_eval:register"],
        # Nodes a component_container can load, as <package>::<name>.
        "rclpy_components": [
            "SkillNode = pacts_ros.nodes.skill_node:SkillNode",
            "PlannerNode = pacts_ros.nodes.planner_node:PlannerNode",
            "SimBridgeNode = pacts_ros.nodes.sim_bridge_node:SimBridgeNode",
            "LifecycleManager = pacts_ros.nodes.lifecycle_manager:LifecycleManager",
        ],
    },
)
