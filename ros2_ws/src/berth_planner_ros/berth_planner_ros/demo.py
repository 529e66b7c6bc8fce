"""Closed-loop berthing demo over ROS 2 DDS (loopback only).

The mock ship and the planner run as separate processes (``berth-mock-ship-node``,
``berth-planner-node`` with periodic replanning); a monitor node in this process records
``odom``, ``wind``, ``plan``, ``plan_path``, ``plan_followed``, ``actuators`` and
``actuator_commands`` to an MCAP bag, and stops the run when the ship rests at the
docking pose within ``acceptance.docking_acceptance`` or on a timeout. Writes
``summary.json``, ``trajectory.png``, ``run.mcap`` and the nodes' logs to ``out``.
"""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from berth_msgs_json import MessageError, Plan, decode
from berth_planner_py.acceptance import (
    docking_acceptance,
    hull_polygons,
    is_berthed,
    min_clearance,
    terminal_error,
    within,
)
from berth_planner_py.closed_loop import LoopResult
from berth_planner_py.errors import InputError
from berth_planner_py.plan_message import from_message
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.signing import PRIVATE_KEY_FILE, PUBLIC_KEY_FILE, write_key_pair
from berth_planner_py.studies.cases import PAPER_CASES
from berth_planner_py.studies.harbour_cases import scenario
from berth_planner_py.trajectory import Trajectory

from . import conversions as conv

PACKAGE = "berth_planner_ros"
TOPICS = {
    "odom": "nav_msgs/msg/Odometry",
    "wind": "geometry_msgs/msg/Vector3Stamped",
    "plan": "std_msgs/msg/String",
    "plan_path": "nav_msgs/msg/Path",
    "plan_followed": "std_msgs/msg/String",
    "actuators": "sensor_msgs/msg/JointState",
    "actuator_commands": "sensor_msgs/msg/JointState",
}


def check_environment() -> None:
    """Refuse to start ROS processes unless discovery is restricted to this machine."""
    rng = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "")
    if rng != "LOCALHOST":
        raise InputError(
            "ROS_AUTOMATIC_DISCOVERY_RANGE",
            f"is {rng or 'unset'}; the demo runs only with LOCALHOST "
            "(export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)",
        )


def fastdds_profile() -> Path | None:
    """The package's loopback-only Fast DDS profile (source tree or installed share)."""
    here = Path(__file__).resolve().parents[1] / "config" / "fastdds_localhost.xml"
    if here.exists():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory

        p = Path(get_package_share_directory(PACKAGE)) / "config" / "fastdds_localhost.xml"
        return p if p.exists() else None
    except (ImportError, LookupError, OSError):
        return None


def loopback_environment() -> None:
    """Set, unless set already, a ROS_DOMAIN_ID for this run and the package's
    loopback-only Fast DDS profile, for this process and the nodes it starts."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
    profile = fastdds_profile()
    if profile is not None:
        os.environ.setdefault("FASTDDS_DEFAULT_PROFILES_FILE", str(profile))
        os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(profile))


def node_commands(
    ship: str,
    start,
    wind,
    time_scale: float,
    keys,
    mock=(),
    planner=(),
    tracking: bool = True,
    latency: float = 0.0,
) -> dict[str, list[str]]:
    """The command lines of the mock ship, the planner node and (``tracking``) the plan
    tracker: ship ``ship`` starting at ``start`` (lab order) in ``wind`` (speed m/s,
    direction rad), on the mock ship's clock when ``time_scale`` != 1, plans signed with
    ``keys`` (private, public); ``mock`` and ``planner``: further ``-p`` arguments of each.
    The mock ship applies the tracker's commands up to COMMAND_TICKS odometry periods old,
    plus its odometry ``latency`` [s] (a command carries the stamp of the odometry it
    answers); without the tracker never (it follows its plans open loop)."""
    from .mock_ship_node import DEFAULT_RATE

    sim_clock = time_scale != 1.0
    timeout = COMMAND_TICKS * time_scale / DEFAULT_RATE + latency if tracking else 0.0
    tracker = {
        "tracker": [
            _executable("berth-plan-tracker-node"),
            "--ros-args",
            *_param("ship", ship),
            *_param("trusted_keys", str(keys[1])),
        ]
    }
    return {
        "mock_ship": [
            _executable("berth-mock-ship-node"),
            "--ros-args",
            *_param("ship", ship),
            *_param("initial_state", list(start)),
            *_param("wind_speed", float(wind[0])),
            *_param("wind_direction", float(wind[1])),
            *_param("time_scale", float(time_scale)),
            *_param("publish_clock", sim_clock),
            *_param("trusted_keys", str(keys[1])),
            *_param("command_timeout", float(timeout)),
            *mock,
        ],
        "planner": [
            _executable("berth-planner-node"),
            "--ros-args",
            *_param("ship", ship),
            *_param("use_sim_time", sim_clock),
            *_param("signing_key", str(keys[0])),
            *planner,
        ],
        **(tracker if tracking else {}),
    }


#: Wall seconds a demo waits for its first plan (``run_demo(first_plan_wait=...)``): the
#: planner node's cold plan and each of its recomputations at their 60 s bound, and more.
FIRST_PLAN_WAIT = 300.0

#: How many odometry periods (the mock ship's default rate) old the tracker's commands may
#: be when applied (one period is the round trip odom -> command).
COMMAND_TICKS = 3


def _executable(name: str) -> str:
    local = Path(sys.executable).parent / name
    found = str(local) if local.exists() else shutil.which(name)
    if found is None:
        raise InputError(
            "executables",
            f"{name} not found (pip install -e "
            "ros2_ws/src/berth_planner_ros, or source a colcon install)",
        )
    return found


def _param(name: str, value) -> list[str]:
    if isinstance(value, bool):
        value = "true" if value else "false"
    elif isinstance(value, (list, tuple)):
        value = "[" + ",".join(f"{float(v)!r}" for v in value) + "]"
    elif isinstance(value, float):
        value = repr(value)
    return ["-p", f"{name}:={value}"]


class _Monitor:
    """rclpy node of the demo: records the topics and watches for the berthed condition."""

    def __init__(self, bag, goal, tol) -> None:
        import rclpy
        from geometry_msgs.msg import Vector3Stamped
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        self.tol = tol  # the berthed rule's tolerances at the ship's scale
        from rclpy.signals import SignalHandlerOptions

        self.ctx = rclpy.Context()
        # Python's own SIGINT handling: Ctrl-C raises KeyboardInterrupt in the demo's loop,
        # which stops the node processes (rclpy's handler would only shut the context down)
        rclpy.init(context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("berth_demo_monitor", context=self.ctx)
        latched = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.bag, self.goal = bag, goal
        self.t: list[float] = []
        self.states: list[tuple[float, ...]] = []
        self.plans: list[Trajectory] = []
        for topic, dtype in TOPICS.items():
            bag.add_topic(topic, dtype)
        n = self.node
        n.create_subscription(Odometry, "odom", self._odom, 20)
        n.create_subscription(Vector3Stamped, "wind", self._wind, 20)
        n.create_subscription(String, "plan", self._plan, latched)
        n.create_subscription(PathMsg, "plan_path", lambda m: bag.write("plan_path", m), latched)
        n.create_subscription(
            String, "plan_followed", lambda m: bag.write("plan_followed", m), latched
        )
        for topic in ("actuators", "actuator_commands"):
            n.create_subscription(JointState, topic, lambda m, t=topic: bag.write(t, m), 20)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(n)

    def _odom(self, msg) -> None:
        self.bag.write("odom", msg)
        s = conv.odom_to_state(msg)
        if all(math.isfinite(v) for v in s):
            self.t.append(conv.stamp_to_sec(msg.header.stamp))
            self.states.append(s)

    def _wind(self, msg) -> None:
        self.bag.write("wind", msg)

    def _plan(self, msg) -> None:
        self.bag.write("plan", msg)
        try:
            self.plans.append(from_message(decode(msg.data, Plan)))
        except MessageError:
            pass

    def errors(self) -> dict | None:
        """The last state's ``acceptance.terminal_error`` (None before any state)."""
        return terminal_error(self.states[-1], self.goal) if self.states else None

    def berthed(self) -> bool:
        return bool(self.states) and is_berthed(self.states[-1], self.goal, self.tol)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def _hold_summary(monitor: _Monitor, berthed_at: tuple[float, int, int]) -> dict:
    """How the ship held at the berth after berthing: the simulated time, the largest
    errors over it, the share of its states within the berthed tolerance, whether its
    last state is still berthed, and the plans meanwhile."""
    sim, k, n_plans = berthed_at
    err = terminal_error(np.array(monitor.states[k:]), monitor.goal)
    return {
        "from_sim": sim,
        "duration": float(monitor.t[-1] - monitor.t[k]) if len(monitor.t) > k else 0.0,
        "max_position_error": float(np.max(err["position"])),
        "max_heading_error": float(np.max(err["heading"])),
        "berthed_share": float(np.mean(within(err, monitor.tol))),
        "still_berthed": monitor.berthed(),
        "plans": len(monitor.plans) - n_plans,
    }


class _Outage:
    """A process fault injected into the demo: SIGKILL of process ``name`` ("planner" or
    "mock_ship") after ``after`` plans, a new one ``down`` wall seconds later. A mock ship
    starts again as a new simulation: at its initial state, waiting for a plan, on a new
    clock. ``record`` says when (simulated time)."""

    def __init__(self, after: int, down: float, name: str = "planner") -> None:
        self.after, self.duration, self.name = after, down, name
        self.killed_at: float | None = None  # monotonic s
        self.down = False
        self.record: dict = {"after_plans": after, "down_wall_s": down}

    def step(self, procs, cmd, logs: Path, n_plans: int, monitor, log) -> None:
        sim = monitor.t[-1] if monitor.t else 0.0
        if self.killed_at is None and n_plans >= self.after:
            procs[self.name].kill()  # SIGKILL: no shutdown, no last words
            procs[self.name].wait(timeout=10)
            self.killed_at, self.down = time.monotonic(), True
            self.record["killed_at_sim"] = sim - monitor.t[0] if monitor.t else 0.0
            log(f"fault: {self.name} killed (SIGKILL) after {n_plans} plans")
        elif self.down and time.monotonic() - self.killed_at >= self.duration:
            procs[self.name] = subprocess.Popen(
                cmd,
                stdout=open(logs / f"{self.name}_restarted.log", "w"),
                stderr=subprocess.STDOUT,
                env=dict(os.environ),
            )
            self.down = False
            self.record["restarted_at_sim"] = sim - monitor.t[0] if monitor.t else 0.0
            self.record["plans_before_restart"] = n_plans
            log(f"fault: {self.name} started again after {self.duration:g} s")


def demo_keys(directory: Path) -> tuple[Path, Path]:
    """The demo's key pair (private, public) in ``directory``, made on first use: the
    planner signs its plans, the mock ship takes only plans signed with it."""
    private, public = directory / PRIVATE_KEY_FILE, directory / PUBLIC_KEY_FILE
    if private.is_file() and public.is_file():
        return private, public
    return write_key_pair(directory)


def _stop(procs: dict[str, subprocess.Popen]) -> None:
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs.values():
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=5)


def run_demo(
    out: Path,
    case: int = 6,
    ship: str = "A",
    replan_period: float = 10.0,
    max_time: float = 600.0,
    time_scale: float = 1.0,
    model_mismatch: float = 1.0,
    n_segments: int = 30,
    log=print,
    noise=(0.0, 0.0, 0.0, 0.0),
    harbour: str | None = None,
    kill_planner_after: int | None = None,
    planner_down: float = 8.0,
    hold_after: float = 0.0,
    tracking: bool = True,
    odom_gap: tuple[float, float] | None = None,
    kill_ship_after: int | None = None,
    ship_down: float = 3.0,
    start=None,
    wind=None,
    disturbances: dict | None = None,
    first_plan_wait: float = FIRST_PLAN_WAIT,
) -> dict:
    """Berth from a paper case, or from the scenario of a built-in ``harbour``
    (docs/harbours.md), over ROS; returns the summary (also in summary.json).
    ``noise``: the mock ship's odometry 1-sigma (position m, heading rad, speed m/s, yaw
    rate rad/s); ``time_scale`` != 1 runs the graph on the mock ship's /clock.
    ``kill_planner_after``: a fault injected after that many plans: the planner process
    is killed (SIGKILL) and started again ``planner_down`` wall seconds later.
    ``hold_after``: simulated seconds the run goes on after berthing, replanning as
    before (station keeping at the berth); ``summary["hold"]`` says how it held.
    ``tracking``: the plan tracker node keeps the ship on its plan (feedback between
    replans); without it the ship applies its plans' commands open loop.
    ``kill_ship_after``: the mock ship process is killed after that many plans and
    started again ``ship_down`` wall seconds later, a new simulation from the start.
    ``odom_gap``: (start, duration) simulated seconds after the first plan during which
    the mock ship publishes no odometry, wind or actuators (a sensor fault).
    ``start`` (lab order) and ``wind`` (speed m/s, direction rad) replace the case's;
    ``disturbances``: the mock ship's disturbance parameters (docs/disturbances.md:
    ``gust_intensity``, ``current``, ``model_errors``, ``odom_latency``, ``wind_noise``,
    ``current_noise``, ``noise_seed``, ``actuator_fault``, ``fault_at``), e.g. a
    closed-loop study case's (``closed_loop_study.mock_ship_parameters``).
    ``first_plan_wait`` [s, wall]: the run ends (``stop_reason`` "no valid plan") when no
    plan has arrived by then; a mock ship waiting for its first plan holds its clock, so
    ``max_time`` alone would never end such a run."""
    from .bag import BagWriter
    from .mock_ship_node import noise_sigmas

    check_environment()
    if case not in PAPER_CASES:
        raise InputError("case", f"expected 1..{len(PAPER_CASES)}")
    if not (time_scale > 0 and replan_period > 0 and max_time > 0):
        raise InputError("time_scale", "time_scale, replan_period and max_time must be > 0")
    for field, after in (
        ("kill_planner_after", kill_planner_after),
        ("kill_ship_after", kill_ship_after),
    ):
        if after is not None and after < 1:
            raise InputError(field, f"expected a number of plans >= 1, got {after}")
    if kill_planner_after is not None and kill_ship_after is not None:
        raise InputError(
            "kill_ship_after", "one process fault at a time (kill_planner_after given)"
        )
    if not (math.isfinite(first_plan_wait) and first_plan_wait > 0.0):
        raise InputError("first_plan_wait", f"expected seconds > 0, got {first_plan_wait}")
    if not (math.isfinite(ship_down) and ship_down >= 0.0):
        raise InputError("ship_down", f"expected seconds >= 0, got {ship_down}")
    if not (math.isfinite(hold_after) and hold_after >= 0.0):
        raise InputError("hold_after", f"expected seconds >= 0, got {hold_after}")
    if not (math.isfinite(planner_down) and planner_down >= 0.0):
        raise InputError("planner_down", f"expected seconds >= 0, got {planner_down}")
    gap = [float(v) for v in odom_gap] if odom_gap is not None else [0.0, 0.0]
    if len(gap) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in gap):
        raise InputError("odom_gap", f"expected start,duration in s >= 0, got {odom_gap}")
    try:
        noise = noise_sigmas(noise)
    except (TypeError, ValueError) as exc:
        raise InputError("noise", str(exc)) from None
    loopback_environment()
    out.mkdir(parents=True, exist_ok=True)
    keys = demo_keys(out / "keys")
    # build (or load from the compiled cache) the node's NLP here first: the planner node's
    # own build is then a cache hit, and the port/domain are at hand for the summary
    options = PlannerOptions(n_segments=n_segments)
    port, start0, wind0 = scenario(case, harbour)
    start = list(start0 if start is None else start)
    wind = tuple(wind0 if wind is None else wind)
    extra = _disturbance_params(disturbances or {})
    planner = Planner(ship, port=port, options=options)
    setup = planner.prepare()
    log(
        f"NLP ready in {setup:.1f} s (ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, "
        "discovery LOCALHOST)"
    )
    wall0 = time.perf_counter()  # the run proper: from starting the nodes
    # faster than real time: the mock ship is the clock (/clock), the planner follows it
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    procs: dict[str, subprocess.Popen] = {}
    cmds = node_commands(
        ship,
        start,
        wind,
        time_scale,
        keys,
        mock=[
            *_param("noise", noise),
            *_param("model_mismatch", float(model_mismatch)),
            *_param("odom_gap", gap),
            *extra,
        ],
        planner=[
            *(_param("port", harbour) if harbour else []),  # none: the node's pond
            *_param("n_segments", int(n_segments)),
            *_param("replan_period", float(replan_period)),
        ],
        tracking=tracking,
        latency=float((disturbances or {}).get("odom_latency", 0.0)),
    )
    bag = BagWriter(out / "run.mcap")
    monitor = None
    try:
        monitor = _Monitor(bag, planner.goal, docking_acceptance(planner.model.params.froude_ratio))
        for name, cmd in cmds.items():
            procs[name] = subprocess.Popen(
                cmd,
                stdout=open(logs / f"{name}.log", "w"),
                stderr=subprocess.STDOUT,
                env=dict(os.environ),
            )
        t_first, last_report, n_plans = None, 0.0, 0
        reason = "timeout"
        berthed_at: tuple[float, int, int] | None = None  # sim s, states, plans then
        outage = None
        if kill_planner_after:
            outage = _Outage(kill_planner_after, planner_down, "planner")
        elif kill_ship_after:
            outage = _Outage(kill_ship_after, ship_down, "mock_ship")
        while True:
            monitor.spin(0.5)
            if outage is not None:
                outage.step(procs, cmds[outage.name], logs, len(monitor.plans), monitor, log)
            for name, p in procs.items():
                if p.poll() is not None and not (outage and outage.down and name == outage.name):
                    raise RuntimeError(
                        f"{name} exited with {p.returncode}; see {logs / (name + '.log')}"
                    )
            if monitor.t and t_first is None:
                t_first = monitor.t[0]
            sim = (monitor.t[-1] - t_first) if monitor.t else 0.0
            if len(monitor.plans) != n_plans or time.monotonic() - last_report > 15:
                n_plans, last_report = len(monitor.plans), time.monotonic()
                e = monitor.errors()
                where = (
                    f"distance to berth={e['position']:.2f} m  speed={e['speed']:.3f} m/s"
                    if e
                    else "no odometry yet"
                )
                log(f"t={sim:6.1f} s  plans={n_plans:3d}  {where}")
            if berthed_at is None and monitor.plans and monitor.berthed():
                berthed_at = (sim, len(monitor.states), len(monitor.plans))
                if hold_after > 0.0:
                    log(f"t={sim:6.1f} s  berthed; holding for {hold_after:g} s")
            if berthed_at is not None and sim >= berthed_at[0] + hold_after:
                reason = "berthed"
                break
            if berthed_at is None and sim > max_time:
                break
            if not monitor.plans and time.perf_counter() - wall0 > first_plan_wait:
                reason = "no valid plan"
                log(f"no plan within {first_plan_wait:g} s (wall): stopping")
                break
    finally:
        _stop(procs)
        if monitor is not None:
            monitor.close()
        bag.close()
    summary = _summary(
        monitor,
        planner,
        reason,
        time.perf_counter() - wall0,
        out,
        case,
        ship,
        model_mismatch,
        time_scale,
        harbour,
    )
    summary["tracking"] = tracking
    if gap[1] > 0.0:
        summary["odom_gap"] = {"start_after_first_plan": gap[0], "duration": gap[1]}
    summary["setup_time"] = round(setup, 2)  # NLP build (a compile on a fresh machine)
    if hold_after > 0.0 and berthed_at is not None:
        summary["hold"] = _hold_summary(monitor, berthed_at)
    if outage is not None:
        before = outage.record.get("plans_before_restart", summary["replans"])
        summary[f"{outage.name.replace('mock_', '')}_outage"] = {
            **outage.record,
            "plans_after_restart": summary["replans"] - before,
        }
    summary["odometry_noise"] = noise
    summary["disturbances"] = dict(disturbances or {})
    summary["start"] = [float(v) for v in start]
    summary["wind"] = {"speed": float(wind[0]), "direction": float(wind[1])}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    _plot(monitor, planner, summary, out)
    log(
        f"{'berthed' if summary['berthed'] else 'NOT berthed'} after "
        f"{summary['sim_time']:.1f} s simulated, {summary['replans']} plans, wall "
        f"{summary['wall_time']:.0f} s -> {out / 'summary.json'}"
    )
    return summary


#: The mock ship's disturbance parameters run_demo passes on, with their types.
DISTURBANCE_PARAMS = {
    "gust_intensity": float,
    "noise_seed": int,
    "current": list,
    "model_errors": list,
    "odom_latency": float,
    "wind_noise": list,
    "current_noise": float,
    "actuator_fault": str,
    "fault_at": float,
}


def _disturbance_params(values: dict) -> list[str]:
    """``--ros-args -p`` arguments of the mock ship's disturbance parameters; InputError
    naming an unknown one (the node checks the values)."""
    args: list[str] = []
    for name, value in values.items():
        kind = DISTURBANCE_PARAMS.get(name)
        if kind is None:
            raise InputError(
                f"disturbances.{name}", f"unknown; expected one of {', '.join(DISTURBANCE_PARAMS)}"
            )
        if kind is list:
            value = [float(v) for v in value]
        else:
            value = kind(value)
        args += _param(name, value)
    return args


def _summary(
    monitor: _Monitor,
    planner: Planner,
    reason: str,
    wall: float,
    out: Path,
    case: int,
    ship: str,
    mismatch: float,
    time_scale: float,
    harbour: str | None = None,
) -> dict:
    S = np.array(monitor.states) if monitor.states else np.zeros((0, 6))
    sample = S[:: max(1, len(S) // 400)]
    clear = min_clearance(planner.port, hull_polygons(planner.L, planner.B, sample))
    solve = [p.solver.solve_time for p in monitor.plans]
    tol = monitor.tol
    return {
        "berthed": reason == "berthed",
        "stop_reason": reason,
        "case": case if harbour is None else None,
        "harbour": harbour,
        "ship": ship,
        "sim_time": float(monitor.t[-1] - monitor.t[0]) if monitor.t else 0.0,
        "wall_time": round(wall, 2),
        "replans": len(monitor.plans),
        "final_error": monitor.errors(),
        "acceptance": {
            "position": tol.position,
            "heading": tol.heading,
            "speed": tol.speed,
            "yaw_rate": tol.yaw_rate,
        },
        "solve_time": (
            {
                "median": float(np.median(solve)),
                "p95": float(np.percentile(solve, 95)),
                "max": float(np.max(solve)),
                "n": len(solve),
            }
            if solve
            else None
        ),
        "min_clearance": clear if len(S) else None,
        "model_mismatch": mismatch,
        "time_scale": time_scale,
        "ros_domain_id": int(os.environ["ROS_DOMAIN_ID"]),
        "bag": "run.mcap",
    }


def _plot(monitor: _Monitor, planner: Planner, summary: dict, out: Path) -> None:
    if not monitor.states:
        return
    import matplotlib

    matplotlib.use("Agg")
    from berth_planner_py.plots import plot_closed_loop

    res = LoopResult(
        np.array(monitor.t),
        np.array(monitor.states),
        monitor.plans,
        summary,
        planner.port,
        planner.dom,
    )
    plot_closed_loop(res, planner.port, out / "trajectory.png", planner.dom)
