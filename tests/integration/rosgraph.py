"""Helpers of the ROS integration tests: node processes with log files, and an rclpy test
node spun in a thread (its own context) that watches odom, plan, plan_path and calls
replan."""

from __future__ import annotations

import signal
import subprocess
import threading
import time
from pathlib import Path

import rclpy
from nav_msgs.msg import Odometry
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from berth_planner_ros.planner_node import service_qos

LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def wait_for(pred, timeout: float, step: float = 0.05) -> bool:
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
        # a deep queue: a storm of calls gets its answers in bursts (planner_node.service_qos)
        self.client = self.node.create_client(Trigger, "replan", qos_profile=service_qos())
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
        assert wait_for(fut.done, timeout), f"replan did not answer within {timeout} s"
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
