"""`colcon build` of src/ works as on a machine with ROS 2 Jazzy (the venv stands in for /opt/ros)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import REPO

pytestmark = pytest.mark.slow
VENV = Path(sys.prefix)
PACKAGES = ["tf2_msgs", "prompter_interfaces", "prompter_common", "prompter_sim_bridge", "prompter_perception",
            "prompter_mapping", "prompter_llm", "prompter_controller", "prompter_eval"]


@pytest.mark.timeout(1000)
def test_colcon_builds_every_package_and_installs_ros2_run_layout(tmp_path):
    colcon = shutil.which("colcon", path=str(VENV / "bin"))
    assert colcon, "colcon is pinned in requirements.lock"
    # a copy, so the build leaves no litter in the source tree
    ws = tmp_path / "ws"
    shutil.copytree(REPO / "src", ws / "src", ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    shutil.copytree(REPO / "robot_profiles", ws / "robot_profiles")
    shutil.copytree(REPO / "config", ws / "config")
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV),
               PATH=f"{VENV / 'bin'}:{os.environ['PATH']}", COLCON_HOME=str(tmp_path / "colcon_home"))
    proc = subprocess.run(
        [colcon, "--log-base", str(tmp_path / "log"), "build", "--base-paths", "src",
         "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install"),
         "--event-handlers", "console_cohesion-", "--parallel-workers", "2",
         "--cmake-args", f"-DPython3_EXECUTABLE={VENV / 'bin' / 'python'}", "-DBUILD_TESTING=OFF"],
        cwd=ws, env=env, capture_output=True, text=True, timeout=580)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert f"Summary: {len(PACKAGES)} packages finished" in proc.stdout
    install = tmp_path / "install"
    # what `ros2 run PKG EXE` and get_package_share_directory look for
    for pkg, exes in {"prompter_sim_bridge": ["sim_bridge"], "prompter_perception": ["language", "vision"],
                      "prompter_mapping": ["semantic_map"], "prompter_llm": ["collocation"],
                      "prompter_controller": ["controller"], "prompter_eval": ["prompter-benchmark", "prompter-inprocess"]}.items():
        for exe in exes:
            assert (install / pkg / "lib" / pkg / exe).is_file(), f"{pkg}/{exe} missing"
    for pkg in PACKAGES:
        assert (install / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists()
        assert (install / pkg / "share" / pkg / "package.xml").exists()
    assert (install / "prompter_common" / "share" / "prompter_common" / "robot_profiles" / "alfred_agent.yaml").exists()
    assert (install / "prompter_common" / "share" / "prompter_common" / "config" / "learned_vision.yaml").exists()

    # The install alone runs the graph: with its setup.bash sourced (the venv standing in for
    # /opt/ros after it, as an underlay), nodes, profiles and config come from the install.
    clean = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH", "CMAKE_PREFIX_PATH")}
    where = ("from prompter_common.launch import node_executable; from prompter_common.profile import profiles_dir; "
             "from prompter_common.switches import config_dir; "
             "print(node_executable('prompter_controller', 'controller')); print(profiles_dir()); print(config_dir())")
    script = (f"source {install}/setup.bash && export AMENT_PREFIX_PATH=$AMENT_PREFIX_PATH:{VENV} && "
              f"{VENV / 'bin' / 'python'} -c \"{where}\" && "
              f"{install}/prompter_eval/lib/prompter_eval/prompter-run-episode "
              "--episode procedural/room/pick_and_place_simple/1 --set search=uniform --timeout 240")
    run = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=dict(clean, ROS_DOMAIN_ID=os.environ["ROS_DOMAIN_ID"]),
                         capture_output=True, text=True, timeout=400)
    lines = run.stdout.splitlines()
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert lines[0] == str(install / "prompter_controller" / "lib" / "prompter_controller" / "controller")
    assert lines[1].startswith(str(install / "prompter_common" / "share")) and lines[1].endswith("robot_profiles")
    assert lines[2].startswith(str(install / "prompter_common" / "share")) and lines[2].endswith("config")
    assert "episode procedural/room/pick_and_place_simple/1: success 1" in run.stdout, run.stdout[-2000:]
