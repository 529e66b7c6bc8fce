"""colcon builds the ament_python package into a temporary build/install base."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

PKG = "berth_planner_ros"


def test_colcon_build_installs_executables(ros_env, venv_bin, repo_root, tmp_path):
    colcon = venv_bin / "colcon"
    if not colcon.exists():
        colcon = shutil.which("colcon")
        if colcon is None:
            pytest.skip("colcon is not installed")
    env = dict(ros_env)
    env["PATH"] = f"{venv_bin}{os.pathsep}{env.get('PATH', '')}"
    env["COLCON_HOME"] = str(tmp_path / "colcon_home")
    cmd = [
        str(colcon),
        "--log-base",
        str(tmp_path / "log"),
        "build",
        "--base-paths",
        str(repo_root / "ros2_ws" / "src"),
        "--build-base",
        str(tmp_path / "build"),
        "--install-base",
        str(tmp_path / "install"),
        "--packages-select",
        PKG,
    ]
    run = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, f"colcon failed:\n{run.stdout}\n{run.stderr}"

    install = tmp_path / "install"
    # isolated layout (colcon's default) or merged layout
    roots = [install / PKG, install]
    exe_dirs = [r / "lib" / PKG for r in roots]
    assert any((d / "planner_node").is_file() for d in exe_dirs), run.stdout
    assert any((d / "mock_ship_node").is_file() for d in exe_dirs), run.stdout
    # the nodes run on the first python3 on PATH (a venv with the core), not colcon's
    exe = next(d / "planner_node" for d in exe_dirs if (d / "planner_node").is_file())
    assert exe.read_text().splitlines()[0] == "#!/usr/bin/env python3"
    marker = [r / "share" / "ament_index" / "resource_index" / "packages" / PKG for r in roots]
    assert any(m.is_file() for m in marker), "package missing from the ament index"
    shares = [r / "share" / PKG for r in roots]
    assert any((s / "package.xml").is_file() for s in shares)
    assert any((s / "config" / "fastdds_localhost.xml").is_file() for s in shares)
    assert any((s / "config" / "planner.yaml").is_file() for s in shares)
    assert any((s / "launch" / "berthing_demo.launch.py").is_file() for s in shares)
