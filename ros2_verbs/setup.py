from setuptools import find_packages, setup

package_name = "ros2_verbs"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "pyyaml>=6", "rosbags>=0.11"],
    zip_safe=True,
    maintainer="PACTS team",
    maintainer_email="pacts@example.com",
    description="The ros2 command line verbs (run, launch, node, lifecycle, topic, service, "
                "action, param, interface, bag) over rclpy, for machines without ros2cli, "
                "launch_ros and rosbag2: the pacts-ros command.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["pacts-ros = ros2_verbs.cli:main"]},
)
