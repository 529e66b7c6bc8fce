"""The plan tracker node and the mock ship's use of its commands, in-process (real rclpy,
callbacks called directly): commands for the plan the ship follows, bad input refused
with the laws kept, and a ship that applies only fresh commands for its own plan
(docs/ros_interface.md, "Faults"; docs/tracking.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from berth_msgs_json import encode
from berth_planner_py.plan_message import to_message
from berth_planner_py.planner import Planner
from berth_planner_py.signing import load_signer, write_key_pair
from berth_planner_py.studies.cases import case_request
from berth_planner_ros import conversions as conv


@pytest.fixture(scope="module")
def signed(tmp_path_factory):
    """A case-6 plan of ship A as JSON signed by a new key, the key files and the plan."""
    keys = tmp_path_factory.mktemp("keys")
    private, public = write_key_pair(keys)
    pl = Planner("A")
    res = pl.plan(case_request(pl, 6))
    assert res.ok, res.reason
    signer = load_signer(private)
    message = to_message(res.trajectory)
    return {
        "text": encode(signer.sign(message)),
        "unsigned": encode(message),
        "other_ship": encode(signer.sign(dataclasses.replace(message, ship="B"))),
        "public": str(public),
        "plan": res.trajectory,
        "names": pl.limits.names,
    }


@pytest.fixture
def rclpy_args():
    started = []

    def init(*params):
        args = ["--ros-args"]
        for p in params:
            args += ["-p", p]
        rclpy.init(args=args)
        started.append(True)

    yield init
    if started and rclpy.ok():
        rclpy.shutdown()


def _actuators(names, values, stamp: float = 0.0) -> JointState:
    msg = JointState(name=list(names), position=[float(v) for v in values])
    msg.header.stamp = conv.sec_to_stamp(stamp)
    return msg


def test_the_tracker_commands_the_plan_the_ship_follows_and_refuses_bad_input(signed, rclpy_args):
    from berth_planner_ros.tracker_node import PlanTrackerNode

    rclpy_args(f"trusted_keys:={signed['public']}")
    node = PlanTrackerNode()
    sent = []
    node.commands_pub.publish = sent.append
    try:
        plan = signed["plan"]
        x0 = plan.X[:, 0]
        a0 = plan.actuators_for(signed["names"])[:, 0]
        node._on_plan(String(data=signed["text"]))
        node._on_followed(String(data=signed["text"]))
        node._on_actuators(_actuators(signed["names"], a0))
        node._on_odom(
            conv.state_to_odom(x0 + np.array([0.3, 0, 0, 0, 0, 0]), plan.stamp + 1.0, "map", "b")
        )
        assert len(sent) == 1
        cmd = sent[0]
        assert cmd.header.frame_id == plan.plan_id and list(cmd.name) == list(signed["names"])
        assert conv.stamp_to_sec(cmd.header.stamp) == pytest.approx(plan.stamp + 1.0)
        for bad, topic in (
            ("{not json", "plan"),
            (signed["unsigned"], "plan"),
            (signed["other_ship"], "plan_followed"),
        ):
            getattr(node, "_on_plan" if topic == "plan" else "_on_followed")(String(data=bad))
        node._on_odom(conv.state_to_odom(x0, plan.stamp + 1.5, "utm", "b"))
        node._on_actuators(_actuators(signed["names"], [1e6] * len(signed["names"])))
        assert node.refused == {"plan": 2, "plan_followed": 1, "odom": 1, "actuators": 1}
        assert node.followed == plan.plan_id and list(node.laws) == [plan.plan_id]
        node._on_odom(conv.state_to_odom(x0, plan.stamp + 2.0, "map", "b"))
        assert len(sent) == 2  # still tracking, from the last good actuator report
        far = x0.copy()
        far[0] += 20.0  # past the plan's end and far from its berth: stopped where it is
        node._on_odom(conv.state_to_odom(far, plan.end + 5.0, "map", "b"))
        assert len(sent) == 3 and sent[-1].header.frame_id == plan.plan_id
    finally:
        node.destroy_node()


def test_the_ship_applies_only_fresh_commands_for_the_plan_it_follows(signed, rclpy_args):
    from berth_planner_ros.mock_ship_node import MockShipNode

    plan = signed["plan"]
    start = ",".join(repr(float(v)) for v in plan.X[:, 0])
    rclpy_args(f"initial_state:=[{start}]", "command_timeout:=1.0")
    node = MockShipNode()
    try:
        node.t_sim = plan.stamp
        node._on_plan(String(data=signed["text"]))
        assert node.plan is not None and node.plan.plan_id == plan.plan_id
        names = signed["names"]
        c = plan.actuators_for(names)[:, 0] + [0.1, 0.1, 0.0, 5.0]

        def command(stamp, plan_id=plan.plan_id, values=c):
            msg = _actuators(names, values)
            msg.header.stamp = conv.sec_to_stamp(stamp)
            msg.header.frame_id = plan_id
            return msg

        node._on_command(command(plan.stamp))
        assert np.allclose(node._tracked_command(), c)
        node.t_sim = plan.stamp + 1.5  # older than command_timeout: the plan's own commands
        assert node._tracked_command() is None
        node._on_command(command(node.t_sim, plan_id="another"))
        assert node._tracked_command() is None
        refused = node.refused
        node._on_command(command(node.t_sim, values=[1e6] * len(names)))
        assert node.refused == refused + 1
        assert node.command[0] == "another"  # the refused message changed nothing
        node._on_command(command(node.t_sim))
        a_before = node.a.copy()
        node._advance()  # one tick under the tracker's commands: the blades move toward them
        rudders = [names.index("delta_port"), names.index("delta_stbd")]
        assert np.all(np.abs(node.a - c)[rudders] < np.abs(a_before - c)[rudders])
    finally:
        node.destroy_node()


def test_the_tracker_reports_an_actuator_that_does_not_follow_its_commands(signed, rclpy_args):
    """The ship reports its bow thruster still while the tracker commands it to push the
    ship back onto its plan (in unstamped reports, taken as of the latest odometry): an
    ERROR diagnostic names the thruster within a few seconds, 'lost_actuators' names it
    for the planner, the law is built again without it, and the tracker keeps
    commanding."""
    from berth_planner_ros.tracker_node import PlanTrackerNode

    rclpy_args(f"trusted_keys:={signed['public']}")
    node = PlanTrackerNode()
    sent, diags, lost = [], [], []
    node.commands_pub.publish = sent.append
    node.diag_pub.publish = diags.append
    node.lost_pub.publish = lost.append
    try:
        plan = signed["plan"]
        names = signed["names"]
        node._on_plan(String(data=signed["text"]))
        node._on_followed(String(data=signed["text"]))
        a0 = plan.actuators_for(names)[:, 0]
        for k in range(40):  # 4 s of odometry, the ship 0.5 m to the side of its plan
            t = plan.stamp + 0.1 * k
            x = np.array([np.interp(t, plan.knot_times(), plan.X[i]) for i in range(6)])
            x[2] += 0.5
            node._on_actuators(_actuators(names, a0))  # nothing ever moves (unstamped)
            node._on_odom(conv.state_to_odom(x, t, "map", "b"))
        errors = [d.status[0] for d in diags if d.status[0].level == bytes([2])]
        assert errors and errors[0].name == "plan_tracker: actuators", diags
        assert "does not follow its commands" in errors[0].message
        assert set(node.watch.flagged) >= {"n_bt"}
        assert lost and "n_bt" in lost[-1].name
        assert node.tracker.lim.fixed[names.index("n_bt")] == 0.0
        assert plan.plan_id in node.laws
        assert len(sent) == 40
    finally:
        node.destroy_node()


def test_across_an_odometry_gap_the_tracker_judges_no_actuator(signed, rclpy_args):
    """1 s of odometry, 30 s without any message (the ship followed its plan open loop
    meanwhile, its actuators moved), then odometry again with the actuators elsewhere:
    nothing is flagged (across the gap there is nothing to judge them by); nor while the
    actuator reports stop and the odometry goes on."""
    from berth_planner_ros.tracker_node import PlanTrackerNode

    rclpy_args(f"trusted_keys:={signed['public']}")
    node = PlanTrackerNode()
    diags = []
    node.commands_pub.publish = lambda _msg: None
    node.diag_pub.publish = diags.append
    try:
        plan, names = signed["plan"], signed["names"]
        node._on_plan(String(data=signed["text"]))
        node._on_followed(String(data=signed["text"]))
        a0 = plan.actuators_for(names)[:, 0]
        span = node.lim.phys_hi - node.lim.phys_lo
        a1 = np.clip(a0 + 0.3 * span, node.lim.phys_lo, node.lim.phys_hi)

        def odom(t, a=None):
            if a is not None:
                node._on_actuators(_actuators(names, a, t))
            x = np.array([np.interp(t, plan.knot_times(), plan.X[i]) for i in range(6)])
            node._on_odom(conv.state_to_odom(x, t, "map", "b"))

        for k in range(10):
            odom(plan.stamp + 0.1 * k, a0)
        for k in range(5):  # after the gap, the actuators elsewhere
            odom(plan.stamp + 31.0 + 0.1 * k, a1)
        for k in range(30):  # the actuator reports stop, the odometry goes on
            odom(plan.stamp + 31.5 + 0.1 * k)
        assert not [d for d in diags if d.status[0].level == bytes([2])], diags
        assert not node.watch.flagged
    finally:
        node.destroy_node()


def _noisy_run(signed, filtered: bool) -> tuple[np.ndarray, dict]:
    """Commands (n, n_act) of a tracker node fed 10 s of odometry of a ship exactly on its
    plan plus the closed-loop study's noise (stated in the messages' covariance), with its
    observer on or off; and the node's refused counts after an odometry message whose
    covariance, then one whose position is not a number (its refused counts and
    diagnostic texts)."""
    from berth_planner_ros.tracker_node import PlanTrackerNode

    flag = "true" if filtered else "false"
    rclpy.init(
        args=["--ros-args", "-p", f"trusted_keys:={signed['public']}", "-p", f"observer:={flag}"]
    )
    node = PlanTrackerNode()
    sent = []
    node.commands_pub.publish = sent.append
    diags = []
    node.diag_pub.publish = diags.append
    try:
        plan, names = signed["plan"], signed["names"]
        node._on_plan(String(data=signed["text"]))
        node._on_followed(String(data=signed["text"]))
        noise = (0.02, 0.005, 0.01, 0.002)  # position m, heading rad, speed m/s, yaw rate rad/s
        sd = np.array([noise[0], noise[2], noise[0], noise[2], noise[1], noise[3]])
        rng = np.random.default_rng(7)
        A = plan.actuators_for(names)
        for k in range(100):
            t = plan.stamp + 5.0 + 0.1 * k
            x = np.array([np.interp(t, plan.knot_times(), plan.X[i]) for i in range(6)])
            a = [np.interp(t, plan.knot_times(), A[j]) for j in range(len(names))]
            node._on_actuators(_actuators(names, a, t))
            z = x + sd * rng.standard_normal(6)
            node._on_odom(conv.state_to_odom(z, t, "map", "b", noise))
        bad = conv.state_to_odom(x, t + 0.1, "map", "b", noise)
        bad.pose.covariance[0] = float("nan")
        node._on_odom(bad)
        nowhere = conv.state_to_odom(x, t + 0.2, "map", "b", noise)
        nowhere.pose.pose.position.x = float("nan")
        node._on_odom(nowhere)
        texts = [d.status[0].message for d in diags]
        return np.array([m.position for m in sent]), {"refused": dict(node.refused), "texts": texts}
    finally:
        node.destroy_node()
        rclpy.shutdown()


def test_the_observer_keeps_odometry_noise_out_of_the_commands(signed):
    """The same noisy odometry of a ship on its plan: with the observer (default) the
    command changes from one message to the next are a fraction of those without; a
    covariance or a position that is not a number is refused, naming the field."""
    filtered, refused = _noisy_run(signed, True)
    raw, _ = _noisy_run(signed, False)
    assert filtered.shape == (100, len(signed["names"]))  # the bad messages got none
    raw = raw[:100]  # without the observer the covariance is not read
    span = np.array([140.0, 140.0, 20.0, 54.0]) * np.array([np.pi / 180, np.pi / 180, 1, 1])
    chatter = {
        k: np.abs(np.diff(C[20:], axis=0) / span).mean() for k, C in (("f", filtered), ("r", raw))
    }
    assert chatter["f"] < 0.4 * chatter["r"], chatter
    assert refused["refused"] == {"odom": 2}
    assert "pose.covariance" in refused["texts"][-2]
    assert "not finite" in refused["texts"][-1]
