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
    install_requires=[
        "numpy>=2.0,<3",
        "torch>=2.4",
        "diffusers>=0.36",
        "safetensors>=0.4",
        "pyarrow>=18",
        "pandas>=2.2",
        "av>=14",
        "tqdm>=4.66",
        "pyyaml>=6",
        "gymnasium>=1.2",
        "matplotlib>=3.9",
        "unified-planning>=1.3",
        "up-pyperplan>=1.1",
        "up-fast-downward>=0.5",
        "starlette>=0.46",
        "uvicorn>=0.34",
    ],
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
