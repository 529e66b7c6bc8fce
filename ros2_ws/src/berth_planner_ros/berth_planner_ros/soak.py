"""``berth-planner soak``: many consecutive replans through the planner node over real DDS
(a benchmark, docs/studies.md, "Soak"). The mock ship runs a paper case at a fast time
scale; a driver node calls ``replan`` back to back and, whenever the ship comes within
RESET_DISTANCE ship lengths of the berth, sends it back to its start (``mock_ship/reset``)
so that it is under way for every replan. Every ``every`` replans it samples the planner
process: resident memory, open file descriptors and threads (from /proc, Linux), and the
solve times of the replans since the last sample."""

from __future__ import annotations

import json
import math
import os
import subprocess
import time
from pathlib import Path

import numpy as np

from berth_planner_py.errors import InputError
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.studies.cases import PAPER_CASES
from berth_planner_py.studies.harbour_cases import scenario

from . import conversions as conv
from .demo import (
    _param,
    _stop,
    check_environment,
    demo_keys,
    loopback_environment,
    node_commands,
)

#: Ship lengths from the berth at which the soak sends the ship back to its start (before
#: it reaches the berth, where the planner would switch to holding it).
RESET_DISTANCE = 2.0
#: Replans before the memory baseline is taken: the allocator, caches and DDS buffers
#: settle over the first ones.
WARMUP = 100
#: Wall seconds a replan call may take before the soak counts it unanswered.
CALL_TIMEOUT = 90.0
VALID = ("optimal", "feasible")  # replan statuses that published a plan


def process_sample(pid: int) -> dict:
    """Resident memory (KiB), threads and open file descriptors of process ``pid``."""
    status = Path(f"/proc/{pid}/status").read_text().splitlines()
    fields = dict(line.split(":", 1) for line in status if ":" in line)
    return {
        "rss_kib": int(fields["VmRSS"].split()[0]),
        "threads": int(fields["Threads"]),
        "fds": len(os.listdir(f"/proc/{pid}/fd")),
    }


class _Driver:
    """The soak's rclpy node: calls ``replan`` and ``mock_ship/reset``, keeps the latest
    odometry."""

    def __init__(self) -> None:
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from std_srvs.srv import Trigger

        from .planner_node import service_qos

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("berth_soak_driver", context=self.ctx)
        self.state: tuple[float, ...] | None = None
        self.node.create_subscription(Odometry, "odom", self._odom, 10)
        self.replan = self.node.create_client(Trigger, "replan", qos_profile=service_qos())
        self.reset = self.node.create_client(Trigger, "mock_ship/reset")
        self.request = Trigger.Request
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def _odom(self, msg) -> None:
        self.state = conv.odom_to_state(msg)

    def distance_to(self, goal) -> float:
        """Distance [m] of the latest odometry from ``goal`` (inf before any)."""
        x = self.state
        return math.inf if x is None else math.hypot(x[0] - goal.x, x[2] - goal.y)

    def spin_until(self, done, timeout: float) -> bool:
        """Spin until ``done()`` (e.g. the odometry of a reset ship has arrived)."""
        end = time.monotonic() + timeout
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
        return bool(done())

    def call(self, client, timeout: float):
        """The response of one call, or None after ``timeout`` wall seconds."""
        future = client.call_async(self.request())
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
        return future.result() if future.done() else None

    def wait_for_services(self, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.replan.service_is_ready() and self.reset.service_is_ready():
                return True
            self.executor.spin_once(timeout_sec=0.1)
        return False

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _window(records: list[dict]) -> dict:
    solve = [r["solve_time"] for r in records if r["status"] in VALID]
    return {
        "solve_median": float(np.median(solve)) if solve else None,
        "solve_max": float(np.max(solve)) if solve else None,
        "valid": len(solve),
        "calls": len(records),
    }


def soak_summary(samples: list[dict], records: list[dict], warmup: int) -> dict:
    """Growth after warm-up: memory (per cent), file descriptors and threads (counts) from
    the first sample at or after ``warmup`` replans (or the first sample) to the last; the
    solve-time trend over the same replans (a least-squares slope of the valid replans'
    solve times, ms per 100 replans)."""
    base = next((s for s in samples if s["replans"] >= warmup), samples[0])
    last = samples[-1]
    valid = [
        (k, r["solve_time"])
        for k, r in enumerate(records)
        if k >= base["replans"] and r["status"] in VALID
    ]
    slope = None
    if len(valid) >= 2:
        k, t = np.array(valid, float).T
        slope = float(np.polyfit(k, t, 1)[0]) * 100 * 1e3
    statuses: dict[str, int] = {}
    for r in records:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    return {
        "warmup_replans": base["replans"],
        "rss_growth_percent": 100.0 * (last["rss_kib"] - base["rss_kib"]) / base["rss_kib"],
        "rss_growth_kib_per_replan": (last["rss_kib"] - base["rss_kib"])
        / max(1, last["replans"] - base["replans"]),
        "fd_growth": last["fds"] - base["fds"],
        "thread_growth": last["threads"] - base["threads"],
        "solve_slope_ms_per_100": slope,
        "statuses": statuses,
    }


def run_soak(
    out: Path,
    replans: int = 1000,
    every: int = 50,
    time_scale: float = 5.0,
    case: int = 6,
    ship: str = "A",
    n_segments: int = 30,
    log=print,
) -> dict:
    """Soak the planner node with ``replans`` consecutive replans (see the module
    docstring); writes and returns ``out/soak.json``."""
    if not (isinstance(replans, int) and replans >= 1):
        raise InputError("replans", f"expected a count >= 1, got {replans}")
    if not (isinstance(every, int) and 1 <= every <= replans):
        raise InputError("every", f"expected 1..replans ({replans}), got {every}")
    if not (math.isfinite(time_scale) and 0.0 < time_scale <= 50.0):
        raise InputError("time_scale", f"expected 0 < time_scale <= 50, got {time_scale}")
    if case not in PAPER_CASES:
        raise InputError("case", f"expected 1..{len(PAPER_CASES)}")
    check_environment()
    loopback_environment()
    out.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    port, start, wind = scenario(case, None)
    planner = Planner(ship, port=port, options=PlannerOptions(n_segments=n_segments))
    planner.prepare()  # the node's build is then a cache hit
    cmds = node_commands(
        ship,
        start,
        wind,
        time_scale,
        demo_keys(out / "keys"),
        planner=_param("n_segments", int(n_segments)),
    )
    procs: dict[str, subprocess.Popen] = {}
    driver = None
    records: list[dict] = []
    samples: list[dict] = []
    resets = 0
    wall0 = time.perf_counter()
    try:
        for name, cmd in cmds.items():
            procs[name] = subprocess.Popen(
                cmd, stdout=open(logs / f"{name}.log", "w"), stderr=subprocess.STDOUT
            )
        driver = _Driver()
        if not driver.wait_for_services(120.0):
            raise InputError("planner", f"replan or reset never appeared; see {logs}")
        pid = procs["planner"].pid
        samples.append({"replans": 0, "wall": 0.0, **process_sample(pid)})
        reach = RESET_DISTANCE * planner.L
        while len(records) < replans:
            if procs["planner"].poll() is not None:
                raise InputError("planner", f"the planner process ended; see {logs}")
            t0 = time.perf_counter()
            resp = driver.call(driver.replan, CALL_TIMEOUT)
            records.append(_record(resp, time.perf_counter() - t0))
            if driver.distance_to(planner.goal) < reach:
                driver.call(driver.reset, 10.0)
                driver.spin_until(lambda: driver.distance_to(planner.goal) >= reach, 10.0)
                resets += 1
            if len(records) % every == 0:
                window = _window(records[-every:])
                sample = {
                    "replans": len(records),
                    "wall": time.perf_counter() - wall0,
                    **process_sample(pid),
                    **window,
                    "resets": resets,
                }
                samples.append(sample)
                log(
                    f"{sample['replans']:5d} replans: RSS {sample['rss_kib'] / 1024:.1f} MiB, "
                    f"{sample['fds']} fds, {sample['threads']} threads, median solve "
                    f"{_ms(window['solve_median'])}, {window['valid']}/{window['calls']} valid"
                )
    finally:
        if driver is not None:
            driver.close()
        _stop(procs)
    doc = {
        "ship": ship,
        "case": case,
        "time_scale": time_scale,
        "n_segments": n_segments,
        "replans": len(records),
        "resets": resets,
        "wall_time": time.perf_counter() - wall0,
        "samples": samples,
        "summary": soak_summary(samples, records, WARMUP),
        "ros_domain_id": int(os.environ["ROS_DOMAIN_ID"]),
    }
    (out / "soak.json").write_text(json.dumps(doc, indent=1, allow_nan=False))
    return doc


def _record(resp, wall: float) -> dict:
    """One replan call: its status and solve time (unanswered: status 'unanswered')."""
    from berth_msgs_json import MessageError, PlanStatus, decode

    if resp is None:
        return {"status": "unanswered", "solve_time": None, "wall": wall}
    try:
        st = decode(resp.message, PlanStatus)
    except MessageError:
        return {"status": "undecodable", "solve_time": None, "wall": wall}
    return {"status": st.status, "solve_time": st.solve_time, "wall": wall, "reason": st.reason}


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value * 1e3:.0f} ms"
