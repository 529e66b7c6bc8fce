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


POLICY = ROOT / "ros2_ws" / "src" / "berth_planner_ros" / "security" / "berth_policy.xml"


def _grants(enclave) -> dict[tuple[str, str], set[str]]:
    """(element kind, permission) -> names, e.g. ("topics", "publish") -> {"plan", ...}."""
    out: dict[tuple[str, str], set[str]] = {}
    for group in enclave.iter():
        if group.tag not in ("topics", "services"):
            continue
        for perm, value in group.attrib.items():
            assert value in ("ALLOW", "DENY"), (group.tag, perm, value)
            if value == "ALLOW":
                out.setdefault((group.tag, perm), set()).update(c.text for c in group)
    return out


def test_the_sros2_policy_lets_only_the_planner_publish_plans_and_only_the_ship_odom():
    """The policy has sros2's structure (policy 0.2.0 > enclaves > enclave[path] > profiles >
    profile[ns, node] > topics/services) and grants: `plan` published by the planner
    enclave alone, `actuator_commands` and `lost_actuators` by the tracker enclave alone
    (taken by the ship and the planner), `odom`, `current` and the other ship topics by
    the ship enclave alone (the planner takes them); the planner serves `replan`."""
    import xml.etree.ElementTree as ET

    root = ET.parse(POLICY).getroot()
    assert root.tag == "policy" and root.get("version") == "0.2.0"
    enclaves = {e.get("path"): e for e in root.find("enclaves")}
    assert set(enclaves) == {
        "/berth/planner",
        "/berth/tracker",
        "/berth/mock_ship",
        "/berth/operator",
    }
    for enclave in enclaves.values():
        profiles = enclave.find("profiles").findall("profile")
        assert profiles and all(p.get("ns") == "/" and p.get("node") for p in profiles)
    grants = {path: _grants(e) for path, e in enclaves.items()}
    publishers = {
        topic: {path for path, g in grants.items() if topic in g.get(("topics", "publish"), ())}
        for topic in (
            "plan", "actuator_commands", "lost_actuators", "odom", "wind", "current",
            "actuators", "plan_followed", "clock",
        )
    }  # fmt: skip
    assert publishers["plan"] == {"/berth/planner"}
    assert publishers["actuator_commands"] == {"/berth/tracker"}
    assert "actuator_commands" in grants["/berth/mock_ship"][("topics", "subscribe")]
    assert publishers["lost_actuators"] == {"/berth/tracker"}
    planner_takes = grants["/berth/planner"][("topics", "subscribe")]
    for topic in ("odom", "wind", "current", "actuators", "plan_followed", "clock"):
        assert publishers[topic] == {"/berth/mock_ship"}, topic
        assert topic in planner_takes, topic
    assert "lost_actuators" in planner_takes
    assert "replan" in grants["/berth/planner"][("services", "reply")]
    assert "replan" in grants["/berth/operator"][("services", "request")]
    script = (POLICY.parent / "make_keystore.sh").read_text()
    assert "generate_artifacts" in script and POLICY.name in script
    assert "ros-jazzy-sros2" in DOCKERFILE.read_text()
