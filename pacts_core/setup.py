from setuptools import find_packages, setup

package_name = "pacts_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"pacts_core.toolkit.annotate": ["static/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PACTS team",
    maintainer_email="pacts@example.com",
    description="PACTS models, data, toolkit, planning and evaluation (no ROS imports).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["pacts = pacts_core.cli:main"],
        "pacts.commands": [
            "train = pacts_core.training.cli:register",
            "export = pacts_core.training.cli:register_export",
            "label = pacts_core.toolkit.cli:register_label",
            "segment = pacts_core.toolkit.cli:register_segment",
            "annotate = pacts_core.toolkit.annotate.cli:register",
            "eval = pacts_core.evaluation.cli:register",
        ],
    },
)
