"""Where shipped files (pddl/, models/, launch/, config/) live: the ament share dir on a ROS
install, the repository in a development checkout."""

import os
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def shared_file(relative: str | Path) -> Path:
    """Resolves a path relative to the project (e.g. 'pddl/cube_packing/domain.pddl')."""
    relative = Path(relative)
    if relative.is_absolute() or relative.exists():
        return relative
    roots = [Path(os.environ["PACTS_SHARE"])] if "PACTS_SHARE" in os.environ else []
    try:
        from ament_index_python.packages import get_package_share_directory

        roots.append(Path(get_package_share_directory("pacts_ros")))
    except (ImportError, LookupError):
        pass
    roots += [REPO / "pacts_ros", REPO]
    for root in roots:
        if (root / relative).exists():
            return root / relative
    raise FileNotFoundError(f"{relative} not found under {', '.join(str(r) for r in roots)}")
