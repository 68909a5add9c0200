"""Where the package's data files live, found from this file so that it works without ROS."""

from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[3]
CONFIG_DIR = PACKAGE_ROOT / "config"


def config_file(name: str) -> Path:
    """Path of ``config/<name>``; raises FileNotFoundError naming the files that do exist."""
    path = CONFIG_DIR / name
    if not path.is_file():
        present = sorted(p.name for p in CONFIG_DIR.glob("*"))
        raise FileNotFoundError(f"no config file {name!r} in {CONFIG_DIR}; present: {present}")
    return path
