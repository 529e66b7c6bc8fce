"""Static checks of docker/Dockerfile (no Docker engine here): the base image, that every
COPY source exists in the repository, and that DDS defaults to loopback in the image."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "docker" / "Dockerfile"


def instructions() -> list[tuple[str, str]]:
    text = DOCKERFILE.read_text().replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            op, _, rest = line.partition(" ")
            out.append((op.upper(), rest.strip()))
    return out


def test_base_image_is_ros_jazzy():
    ops = instructions()
    assert ops[0] == ("FROM", "ros:jazzy")


def test_every_copy_source_exists():
    copies = [rest.split() for op, rest in instructions() if op == "COPY"]
    assert copies
    for parts in copies:
        for src in parts[:-1]:
            assert (ROOT / src).exists(), src


def test_image_keeps_dds_on_loopback_and_builds_the_workspace():
    text = DOCKERFILE.read_text()
    assert re.search(r"ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST", text)
    profile = re.search(r"FASTRTPS_DEFAULT_PROFILES_FILE=/opt/berth_planner/(\S+)", text)
    assert profile and (ROOT / profile.group(1)).is_file()
    assert "colcon build" in text
