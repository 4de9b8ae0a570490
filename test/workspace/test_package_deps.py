"""Every package.xml declares what its package imports, so rosdep installs it on a fresh ROS
machine: an import nobody declared is found on the developer's machine and missing on the user's."""
import ast
import re
import sys

import pytest
from helpers import REPO

# import name -> rosdep key (ROS packages and ours are their own keys)
KEYS = {"numpy": "python3-numpy", "yaml": "python3-yaml", "pydantic": "python3-pydantic",
        "cv2": "python3-opencv", "scipy": "python3-scipy", "skfmm": "python3-scikit-fmm",
        "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm", "mcap": "python3-mcap",
        "torch": "python3-torch", "transformers": "python3-transformers", "safetensors": "python3-safetensors",
        "pybullet": "python3-pybullet", "hypothesis": "python3-hypothesis"}
# imported only by an opt-in mode and installed from requirements.lock: Ray for `--engine ray`
# (a cluster's hosts get it with the project's pins, not from rosdep)
OPTIONAL = {"ray"}
PACKAGES = sorted(p.name for p in (REPO / "src").iterdir() if (p / p.name / "__init__.py").exists())


def _imports(pkg: str) -> set:
    found = set()
    for f in (REPO / "src" / pkg / pkg).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - {pkg, "__future__"}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_every_import_is_declared_in_package_xml(pkg):
    declared = set(re.findall(r"<(?:\w+_)?depend>\s*([^<\s]+)\s*</", (REPO / "src" / pkg / "package.xml").read_text()))
    missing = sorted(KEYS.get(m, m) for m in _imports(pkg) - OPTIONAL if KEYS.get(m, m) not in declared)
    assert not missing, f"src/{pkg}/package.xml lacks <exec_depend> for {', '.join(missing)}"


def test_the_scan_sees_the_imports_it_must():
    assert len(PACKAGES) == 7
    assert {"cv2", "skfmm", "rclpy"} <= _imports("prompter_controller")
