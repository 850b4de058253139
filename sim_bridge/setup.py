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
    # robosuite (the robosuite envs only) comes from requirements.txt: it pins old numpy.
    install_requires=[
        "pacts_core",
        "numpy>=2.0,<3",
        "gymnasium>=1.2",
        "pymunk>=7,<8",
        "shapely>=2",
        "mujoco>=3.3,<=3.9",
        "pillow>=10",
        "scipy>=1.13",
        "tqdm>=4.66",
    ],
    zip_safe=True,
    maintainer="PACTS team",
    maintainer_email="pacts@example.com",
    description="Simulators, scripted experts, predicate oracles and demonstration recorders.",
    license="Apache-2.0",
    entry_points={
        "pacts.commands": ["record-demos = sim_bridge.record:register"],
    },
)
