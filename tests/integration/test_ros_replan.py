"""planner_node and mock_ship_node as separate processes, driven from an rclpy test node.

Order matters (the module shares one planner process): first the planner alone, to check the
rejections that need no solve (no odometry, NaN, outside the port, stale), then the mock ship
joins and a real replan runs while odometry keeps flowing.
"""

from __future__ import annotations

import json
import math
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
import rclpy
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from berth_msgs_json import Plan, PlanStatus, decode
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions

CLOSE_START = [14.0, 0.2, -2.0, 0.0, 3.14159, 0.0]  # ~17 m from the default goal
N_SEGMENTS = 20
SOLVE_TIMEOUT = 90.0

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _wait(pred, timeout: float, step: float = 0.05) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return bool(pred())


class Proc:
    """One node process; its output goes to a log file shown when a test fails."""

    def __init__(self, name: str, cmd: list[str], env: dict, logdir: Path) -> None:
        self.name = name
        self.log = logdir / f"{name}.log"
        self._fh = open(self.log, "w")  # closed in stop()
        self.p = subprocess.Popen(cmd, env=env, stdout=self._fh, stderr=subprocess.STDOUT)

    def alive(self) -> bool:
        return self.p.poll() is None

    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def stop(self) -> None:
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.p.kill()  # this Popen's own pid only
                self.p.wait(timeout=10)
        self._fh.close()


class Graph:
    """The test's rclpy node (spun in a thread) plus the node processes it started."""

    def __init__(self, env: dict, bin_dir: Path, logdir: Path) -> None:
        self.env, self.bin, self.logdir = env, bin_dir, logdir
        self.procs: dict[str, Proc] = {}
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("integration_test", context=self.ctx)
        self.lock = threading.Lock()
        self.odom_times: list[float] = []
        self.plans: list[str] = []
        self.paths: list[PathMsg] = []
        self.node.create_subscription(Odometry, "odom", self._on_odom, 50)
        self.node.create_subscription(String, "plan", self._on_plan, LATCHED)
        self.node.create_subscription(PathMsg, "plan_path", self._on_path, LATCHED)
        self.client = self.node.create_client(Trigger, "replan")
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_odom(self, msg) -> None:
        with self.lock:
            self.odom_times.append(time.monotonic())

    def _on_plan(self, msg) -> None:
        with self.lock:
            self.plans.append(msg.data)

    def _on_path(self, msg) -> None:
        with self.lock:
            self.paths.append(msg)

    def start(self, name: str, exe: str, *params: str) -> Proc:
        cmd = [str(self.bin / exe), "--ros-args"]
        for p in params:
            cmd += ["-p", p]
        proc = Proc(name, cmd, self.env, self.logdir)
        self.procs[name] = proc
        return proc

    def replan(self, timeout: float) -> tuple[Trigger.Response, float]:
        fut = self.client.call_async(Trigger.Request())
        t0 = time.monotonic()
        assert _wait(fut.done, timeout), f"replan did not answer within {timeout} s"
        return fut.result(), time.monotonic() - t0

    def odom_count(self) -> int:
        with self.lock:
            return len(self.odom_times)

    def close(self) -> None:
        try:
            for proc in self.procs.values():
                proc.stop()
        finally:
            self.executor.shutdown(timeout_sec=2.0)
            self.node.destroy_node()
            rclpy.shutdown(context=self.ctx)
            self.thread.join(timeout=5)


@pytest.fixture(scope="module")
def graph(ros_env, venv_bin, tmp_path_factory):
    for exe in ("berth-planner-node", "berth-mock-ship-node"):
        if not (venv_bin / exe).exists():
            pytest.skip(f"{exe} not installed (pip install -e ros2_ws/src/berth_planner_ros)")
    # compile the node's NLP into the shared cache first (about a minute on a fresh
    # machine), so that the node's own build is a cache hit and the timeouts below hold
    Planner("A", options=PlannerOptions(n_segments=N_SEGMENTS)).prepare()
    g = Graph(ros_env, venv_bin, tmp_path_factory.mktemp("ros_logs"))
    try:
        g.start("planner", "berth-planner-node", f"n_segments:={N_SEGMENTS}")
        yield g
    finally:
        logs = {name: p.output()[-3000:] for name, p in g.procs.items()}
        g.close()
        for name, text in logs.items():
            print(f"----- {name} log (tail) -----\n{text}")


def _odom(x_enu: float, y_enu: float, yaw_ok: bool = True) -> Odometry:
    msg = Odometry()
    msg.header.frame_id = "map"
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x = x_enu
    msg.pose.pose.position.y = y_enu
    msg.pose.pose.orientation.w = 1.0 if yaw_ok else math.nan
    return msg


def _status(resp) -> PlanStatus:
    return decode(resp.message, PlanStatus)


def test_rejections_without_usable_odometry(graph):
    assert graph.client.wait_for_service(timeout_sec=30.0), "replan service never appeared"
    planner = graph.procs["planner"]

    resp, _ = graph.replan(10.0)
    st = _status(resp)
    assert not resp.success and st.status == "rejected", st
    assert "no odometry" in st.reason

    pub = graph.node.create_publisher(Odometry, "odom", 10)
    sub_ready = _wait(lambda: pub.get_subscription_count() >= 2, 10.0)  # planner + test
    assert sub_ready, "the planner never subscribed to odom"
    try:
        pub.publish(_odom(math.nan, 14.0))
        time.sleep(0.5)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "finite" in st.reason, st

        pub.publish(_odom(0.0, 1000.0))  # MMG x0 = 1000 m: far outside the port
        time.sleep(0.5)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "inside the port" in st.reason, st

        # a valid pose (the close start, in ENU), then silence: stale after 2 s
        pub.publish(_odom(-2.0, 14.0))
        time.sleep(2.5)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "stale" in st.reason, st
    finally:
        graph.node.destroy_publisher(pub)
    assert planner.alive(), planner.output()
    with graph.lock:
        assert graph.plans == [], "no plan may be published after rejections"


def test_replan_plans_while_odometry_flows(graph):
    start = "[" + ", ".join(str(v) for v in CLOSE_START) + "]"
    mock = graph.start("mock_ship", "berth-mock-ship-node", f"initial_state:={start}",
                       "rate:=10.0", "wind_speed:=0.3", "wind_direction:=0.5")
    assert _wait(lambda: graph.odom_count() >= 5, 30.0), mock.output()

    # the planner may match the mock's publisher a moment after this node did: until then
    # it still holds the (stale) test odometry and rejects at once, without a solve
    deadline = time.monotonic() + 15.0
    while True:
        n0 = graph.odom_count()
        resp, duration = graph.replan(SOLVE_TIMEOUT)
        n1 = graph.odom_count()
        st = _status(resp)
        if not (st.status == "rejected" and "stale" in st.reason) or \
                time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert resp.success and st.status in ("optimal", "feasible"), st
    assert st.tf is not None and st.tf > 0 and st.plan_id
    rate = (n1 - n0) / duration
    assert duration > 1.0  # a real solve, so the rate is meaningful
    assert rate >= 8.0, f"odometry at {rate:.1f} Hz during a {duration:.1f} s solve"

    assert _wait(lambda: bool(graph.plans), 10.0), "no Plan arrived on 'plan'"
    with graph.lock:
        plan = decode(graph.plans[-1], Plan)
    assert plan.plan_id == st.plan_id
    assert len(plan.t) == N_SEGMENTS + 1
    assert plan.wind.speed == pytest.approx(0.3) and plan.wind.direction == pytest.approx(0.5)
    assert plan.states.x[0] < CLOSE_START[0] + 1.0  # planned from the ship's odometry

    assert _wait(lambda: bool(graph.paths), 10.0), "no Path arrived on 'plan_path'"
    with graph.lock:
        path = graph.paths[-1]
    assert path.header.frame_id == "map" and len(path.poses) == N_SEGMENTS + 1
    # ENU: x_enu = y0, y_enu = x0
    assert path.poses[0].pose.position.x == pytest.approx(plan.states.y[0], abs=1e-6)
    assert path.poses[0].pose.position.y == pytest.approx(plan.states.x[0], abs=1e-6)

    # a late subscriber still gets the plan (transient-local)
    late: list[str] = []
    sub = graph.node.create_subscription(String, "plan", lambda m: late.append(m.data),
                                         LATCHED)
    try:
        assert _wait(lambda: bool(late), 10.0), "late subscriber got no plan"
        assert decode(late[-1], Plan).plan_id == st.plan_id
    finally:
        graph.node.destroy_subscription(sub)
    assert mock.alive() and graph.procs["planner"].alive()


def test_mock_ship_survives_malformed_plan(graph):
    mock = graph.procs.get("mock_ship")
    if mock is None or not mock.alive():
        pytest.skip("mock ship not running (previous test failed)")
    pub = graph.node.create_publisher(String, "plan", LATCHED)
    try:
        assert _wait(lambda: pub.get_subscription_count() >= 2, 10.0)
        pub.publish(String(data='{"schema": "berth_msgs_json/Plan/1", "t": [0, "x"]'))
        pub.publish(String(data=json.dumps({"schema": "berth_msgs_json/Plan/1"})))
        assert _wait(lambda: "malformed plan" in mock.output(), 10.0), mock.output()
    finally:
        graph.node.destroy_publisher(pub)
    n0 = graph.odom_count()
    time.sleep(1.0)
    assert graph.odom_count() - n0 >= 7, "odometry stopped after a malformed plan"
    assert mock.alive(), mock.output()
    out = mock.output()
    assert "following plan" in out or "starts in" in out, out  # the valid plan is kept
