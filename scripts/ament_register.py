"""Registers editable-installed ament_python packages in the venv's ament index, as colcon's
install step would: the package marker, share/<pkg> (package.xml, launch/, config/ and the
data folders of setup.py's data_files, linked so edits show at once) and lib/<pkg>/<exe>.

    python -P scripts/ament_register.py pacts_core sim_bridge pacts_ros
"""

import sys
from importlib.metadata import distribution
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The repository-root folders that a package's setup.py data_files install into its share/.
SHARED_FROM_ROOT = {"pacts_ros": ("pddl", "models")}


def _link(link: Path, target: Path) -> None:
    link.parent.mkdir(parents=True, exist_ok=True)
    if link.is_symlink() or link.exists():
        if link.is_symlink() and link.resolve() == target.resolve():
            return
        link.unlink()
    link.symlink_to(target)


def register(package: str, prefix: Path) -> None:
    source = ROOT / package
    if not (source / "package.xml").is_file():
        raise SystemExit(f"{source} has no package.xml: not an ament package")
    marker = prefix / "share/ament_index/resource_index/packages" / package
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.touch()
    share = prefix / "share" / package
    _link(share / "package.xml", source / "package.xml")
    for folder in ("launch", "config"):
        if (source / folder).is_dir():
            _link(share / folder, source / folder)
    for folder in SHARED_FROM_ROOT.get(package, ()):
        _link(share / folder, ROOT / folder)
    scripts = [e for e in distribution(package).entry_points if e.group == "console_scripts"]
    for entry in scripts:
        _link(prefix / "lib" / package / entry.name, prefix / "bin" / entry.name)


if __name__ == "__main__":
    for name in sys.argv[1:]:
        register(name, Path(sys.prefix))
