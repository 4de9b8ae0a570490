"""Where the installed copies of robot_profiles/ and config/ live."""
from __future__ import annotations

import sys
from pathlib import Path


def installed(name: str) -> Path:
    """``share/prompter_common/<name>``: under the package's prefix in the ament index (a colcon
    install, as ``get_package_share_directory`` finds it), else under this Python's environment."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory("prompter_common")) / name
        if path.is_dir():
            return path
    except (ImportError, KeyError, ValueError):       # not indexed: PackageNotFoundError is a KeyError
        pass
    return Path(sys.prefix) / "share" / "prompter_common" / name
