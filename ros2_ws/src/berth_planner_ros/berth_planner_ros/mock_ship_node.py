"""ROS 2 node ``mock_ship``: a simulated ship that follows the latest valid plan.

Integrates the planner's ship model (optionally with scaled hull coefficients) with the
physical actuator lag; the commands come from the plans on ``plan`` by time: each plan is
followed from its ``stamp`` (this node's simulation time, which is what it stamps ``odom``
with) until the next one starts (``following.schedule``: a plan that has not started yet
is kept until then); when a plan ends with no newer one the ship takes the safe state
(``following.safe_command``: at rest at the plan's end its final actuators, else braking
to rest), never simply the last command. It refuses plans ``following.check_plan``
refuses, with a diagnostic; with ``trusted_keys`` it takes only plans signed by one of
those keys, each key's sequence numbers increasing (``signing.PlanVerifier``). Publishes
``odom`` (pose ENU, twist FLU), ``wind`` (true wind velocity in ENU), ``current``
(geometry_msgs/Vector3Stamped: a current meter's reading of the water's velocity over
ground in ENU, with ``current_noise``) and ``actuators`` (sensor_msgs/JointState: the
actual actuator positions in model units) at ``rate`` Hz, and
``plan_followed`` (the plan it follows as it was received, latched) whenever it switches
plans;
``noise`` adds Gaussian measurement noise to the published odometry (the ship itself is
not disturbed), ``odom_latency`` delays it. The ship meets the disturbances of
docs/disturbances.md (``plant.Plant``, the same implementation as the ROS-free closed
loop): ``gust_intensity`` (Davenport gusts about the mean wind), ``current``,
``model_errors`` per group, ``wind_noise`` on the published wind, and an
``actuator_fault`` ``fault_at`` seconds after the first plan. With
``publish_clock`` it is the clock source (``/clock``, simulation time) for nodes running
with ``use_sim_time``: then ``time_scale`` != 1 runs the whole graph faster than real time.
Commands on ``actuator_commands`` (sensor_msgs/JointState from the ``plan_tracker`` node:
feedback along the plan) are applied instead of the plan's own commands while they track
the plan the ship follows or has just ended (``header.frame_id``) and are at most
``command_timeout`` old on its clock; otherwise the ship follows its plan open loop.
``odom_gap`` = [start, duration] (simulation seconds after the first plan) is a sensor
fault for tests: no ``odom``, ``wind``, ``current`` or ``actuators`` then, while the ship (and
``/clock``) go on.
The ship starts with the actuators a plan starts from when none are known
(``problem.default_actuators``: neutral, a free propeller at half its largest rate), as
the ROS-free closed loop's ship does. The service ``~/reset`` (std_srvs/Trigger) puts the
ship back at ``initial_state`` with those actuators and no plan, as if it had just started
(its clock runs on).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

from berth_msgs_json import MessageError, Plan, decode
from berth_planner_py.disturbances import ACTUATOR_FAULTS, ActuatorFault, from_parameters
from berth_planner_py.errors import InputError
from berth_planner_py.following import check_plan, follow_then_stop, schedule
from berth_planner_py.plan_message import from_message
from berth_planner_py.plant import Plant
from berth_planner_py.problem.request import default_actuators
from berth_planner_py.sensing import MAX_CLOCK_RATE
from berth_planner_py.ships import build_model
from berth_planner_py.ships.model import ERROR_GROUPS
from berth_planner_py.signing import PlanVerifier, load_verifier
from berth_planner_py.simulate import limits
from berth_planner_py.trajectory import Trajectory

from . import conversions as conv
from .params import declare
from .planner_node import latched_qos
from .runtime import run_node

DEFAULT_START = [14.0, 0.2, -2.0, 0.0, 3.14159, 0.0]
MAX_SIM_STEP = 0.05  # s, RK4 step of the simulation
DEFAULT_RATE = 10.0  # Hz of odom, wind and actuators


def noise_sigmas(values) -> list[float]:
    """Odometry noise 1-sigma (position m, heading rad, speed m/s, yaw rate rad/s),
    checked: 4 finite values >= 0 (ValueError otherwise)."""
    sigma = [float(v) for v in values]
    if len(sigma) != 4 or not all(math.isfinite(v) and v >= 0 for v in sigma):
        raise ValueError(f"noise must be 4 finite sigmas >= 0, got {list(values)}")
    return sigma


class MockShipNode(Node):
    def __init__(self) -> None:
        super().__init__("mock_ship")

        def p(name, default, description, bounds=None):
            return declare(self, name, default, description, bounds)

        self.ship = p(
            "ship", "A", "ship: 'A', 'B', 'A_full', 'B_full' or a ship YAML file (docs/scaling.md)"
        )
        start = p(
            "initial_state",
            DEFAULT_START,
            "start state in the MMG frame, lab order x, u, y, v, psi, r",
        )
        self.wind_speed = p("wind_speed", 0.0, "true wind speed, m/s")
        self.wind_direction = p(
            "wind_direction", 0.0, "rad, where the wind comes FROM, clockwise from x0 (paper)"
        )
        self.rate = p("rate", DEFAULT_RATE, "Hz of odom and wind", (0.1, 1000.0))
        self.time_scale = p(
            "time_scale",
            1.0,
            "simulated seconds per wall-clock second (at most the fastest clock a planner "
            "takes, sensing.MAX_CLOCK_RATE)",
            (0.01, MAX_CLOCK_RATE),
        )
        self.publish_clock = p(
            "publish_clock",
            False,
            "publish the simulation time on /clock (for nodes with "
            "use_sim_time; needed when time_scale != 1)",
        )
        mismatch = p(
            "model_mismatch", 1.0, "factor on the hull coefficients (1 = exact)", (0.1, 10.0)
        )
        self.wait_for_plan = p(
            "wait_for_plan", True, "hold the initial state (and the clock) until the first plan"
        )
        noise = p(
            "noise",
            [0.0, 0.0, 0.0, 0.0],
            "odometry noise, 1-sigma: position m, heading rad, speed m/s, yaw rate rad/s",
        )
        noise_seed = p("noise_seed", 0, "seed of the odometry and wind noise and the gusts")
        latency = p(
            "odom_latency", 0.0, "s (simulation time) from a state to its odom message", (0.0, 10.0)
        )
        wind_noise = p("wind_noise", [0.0, 0.0], "wind sensor noise, 1-sigma: speed m/s, rad")
        current_noise = p(
            "current_noise", 0.0, "current meter noise, 1-sigma per component, m/s", (0.0, 10.0)
        )
        gust_intensity = p(
            "gust_intensity",
            0.0,
            "turbulence intensity of Davenport gusts about the mean wind (0 = steady)",
            (0.0, 1.0),
        )
        current = p(
            "current",
            [0.0, 0.0],
            "uniform current: speed m/s and the direction it sets TOWARD, rad cw from x0",
        )
        errors = p(
            "model_errors",
            [1.0] * len(ERROR_GROUPS),
            f"factors on the forces of {', '.join(ERROR_GROUPS)} (1 = exact)",
        )
        fault = p("actuator_fault", "", f"'' or one of {', '.join(ACTUATOR_FAULTS)}")
        self.fault_at = p(
            "fault_at",
            0.0,
            "s (simulation time) after the first plan the fault sets in",
            (0.0, 1e6),
        )
        self.map_frame = p("map_frame", "map", "ENU frame of odom and wind")
        self.base_frame = p("base_frame", "base_link", "FLU body frame of odom")
        trusted = p(
            "trusted_keys",
            "",
            "PEM file of the Ed25519 public keys whose signed plans are taken "
            "(docs/ros_interface.md, 'Signed plans'); '' = any plan, signed or not",
        )
        self.command_timeout = p(
            "command_timeout",
            1.0,
            "s (simulation time) an actuator_commands message is applied after its stamp; "
            "0 = never apply them (open-loop plan following)",
            (0.0, 60.0),
        )
        gap = p(
            "odom_gap",
            [0.0, 0.0],
            "fault injection: [start, duration] s (simulation time after the first plan) "
            "without odom, wind, current and actuators; duration 0 = none",
        )
        if len(gap) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in gap):
            raise ValueError(f"odom_gap must be [start, duration] in s >= 0, got {list(gap)}")
        self.odom_gap = (float(gap[0]), float(gap[1]))
        self.first_plan_at: float | None = None  # simulation s of the first plan followed
        if len(start) != 6 or not all(math.isfinite(s) for s in start):
            raise ValueError(f"initial_state must be 6 finite numbers, got {list(start)}")
        self.noise = noise_sigmas(noise)
        self.verifier: PlanVerifier | None = load_verifier(trusted) if trusted else None

        self.model = build_model(
            self.ship, None, {"hull": float(mismatch)} if mismatch != 1.0 else None
        )
        self.lim = limits(self.model)
        self.L = float(self.model.params["principal"]["L"])
        try:
            self.fault = ActuatorFault(fault, 0.0) if fault else None
            if self.fault is not None:
                self.fault.target(self.lim.names)  # a ship without that actuator: refused now
        except InputError as exc:
            raise ValueError(f"actuator_fault: {exc}") from None
        try:
            self.disturbances = from_parameters(
                self.model,
                (self.wind_speed, self.wind_direction),
                self.time_scale / self.rate,
                gust_intensity,
                current,
                errors,
                latency,
                wind_noise,
                self.noise,
                noise_seed,
                current_noise,
            )
        except InputError as exc:
            raise ValueError(str(exc)) from None
        self.start = np.array(start, dtype=float)
        self.hold = default_actuators(self.lim)  # until the first plan
        self.stopping = False  # in the safe state: the plan it followed has ended
        self.plan: Trajectory | None = None
        self.texts: dict[str, str] = {}  # the JSON received, of the plan and pending ones
        # plans that start later (ascending stamps), each followed from its stamp on
        self.pending: list[Trajectory] = []
        dt_sim = self.time_scale / self.rate
        self.n_sub = max(1, math.ceil(dt_sim / MAX_SIM_STEP))
        self.h = dt_sim / self.n_sub
        self.t_sim = self.get_clock().now().nanoseconds * 1e-9
        self.plant = self._new_plant()

        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if self.publish_clock else None
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.wind_pub = self.create_publisher(Vector3Stamped, "wind", 10)
        self.current_pub = self.create_publisher(Vector3Stamped, "current", 10)
        self.actuators_pub = self.create_publisher(JointState, "actuators", 10)
        self.followed_pub = self.create_publisher(String, "plan_followed", latched_qos())
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.refused = 0  # messages refused so far (plans and actuator commands)
        self.command: tuple[str, float, np.ndarray] | None = None  # plan id, stamp, values
        self.create_subscription(String, "plan", self._on_plan, latched_qos())
        self.create_subscription(JointState, "actuator_commands", self._on_command, 10)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(1.0 / self.rate, self._step)
        self._publish()
        self.get_logger().info(
            f"ship {self.ship} at {list(start)}, wind "
            f"{self.wind_speed} m/s from {self.wind_direction} rad"
        )
        if self.verifier is None:
            self.get_logger().warning("trusted_keys is '': any plan on 'plan' steers this ship")

    def _new_plant(self) -> Plant:
        """The simulated ship at ``initial_state`` now, its actuators at ``self.hold``."""
        wind = (self.wind_speed, self.wind_direction)
        return Plant(
            self.model,
            self.lim,
            self.start,
            self.hold,
            self.disturbances,
            wind,
            self.t_sim,
            self.h,
        )

    @property
    def x(self) -> np.ndarray:
        """The ship's true state (lab order)."""
        return self.plant.x

    @property
    def a(self) -> np.ndarray:
        """Its actuators' true positions."""
        return self.plant.a

    def _on_plan(self, msg: String) -> None:
        try:
            message = decode(msg.data, Plan)
        except MessageError as exc:
            self._refuse(f"ignoring a malformed plan ({exc}); keeping the previous one")
            return
        try:
            signed = self.verifier.check(message) if self.verifier is not None else None
            plan = from_message(message)
            check_plan(plan, self.model.name, self.lim, self.x, self.t_sim, self.plan, self.L)
        except InputError as exc:
            self._refuse(f"ignoring plan {message.plan_id}: {exc}; keeping the previous one")
            return
        if signed is not None:
            self.verifier.accept(*signed)
        self.texts[plan.plan_id] = msg.data
        if plan.stamp > self.t_sim:  # planned for a future instant: switch then
            # a pending plan that starts earlier is still followed until this one starts:
            # the planner predicted this plan's start state along it
            self.pending = schedule(self.pending, plan)
            self.get_logger().info(
                f"plan {plan.plan_id} starts in "
                f"{plan.stamp - self.t_sim:.1f} s (tf={plan.tf:.1f} s)"
            )
        else:
            self.pending = []
            self._follow(plan)

    def _on_command(self, msg: JointState) -> None:
        """Commands of the plan tracker, checked against the actuators' physical ranges."""
        try:
            c = conv.msg_to_actuators(msg, self.lim.names, self.lim.phys_lo, self.lim.phys_hi)
        except InputError as exc:
            self._refuse(f"ignoring actuator_commands: {exc}", "mock_ship: actuator_commands")
            return
        self.command = (msg.header.frame_id, conv.stamp_to_sec(msg.header.stamp), np.array(c))

    def _tracked_command(self) -> np.ndarray | None:
        """The tracker's latest commands if they track the plan followed and are fresh."""
        if self.command is None or self.plan is None or self.command_timeout <= 0.0:
            return None
        plan_id, stamp, c = self.command
        fresh = 0.0 <= self.t_sim - stamp <= self.command_timeout
        return c if plan_id == self.plan.plan_id and fresh else None

    def _on_reset(self, request, response):
        """Back to ``initial_state``, neutral actuators, no plan (the clock runs on)."""
        self.plant = self._new_plant()
        self.first_plan_at = None
        self.plan, self.pending, self.texts, self.stopping = None, [], {}, False
        self.command = None
        response.success = True
        response.message = f"ship back at {self.start.tolist()}, waiting for a plan"
        if not self.wait_for_plan:
            response.message = f"ship back at {self.start.tolist()}"
        self.get_logger().info(f"reset: {response.message}")
        return response

    def _refuse(self, text: str, name: str = "mock_ship: plan") -> None:
        """Log a refused message and report it on ``diagnostics`` (WARN, ``name``)."""
        self.refused += 1
        self.get_logger().warning(text)
        values = {"refused": self.refused}
        stamp = conv.sec_to_stamp(self.t_sim)
        self.diag_pub.publish(conv.diagnostic(name, f"ship {self.ship}", 1, text, values, stamp))

    def _follow(self, plan: Trajectory) -> None:
        """Follow ``plan`` from now on, and say so on ``plan_followed``."""
        self.plan = plan
        if self.first_plan_at is None:
            self.first_plan_at = self.t_sim
            if self.fault is not None:
                at = self.t_sim + float(self.fault_at)
                self.plant.add_fault(ActuatorFault(self.fault.kind, at))
                self.get_logger().info(f"fault injection: {self.fault.kind} at t={at:.1f} s")
        self.followed_pub.publish(String(data=self.texts[plan.plan_id]))
        keep = {p.plan_id for p in self.pending} | {plan.plan_id}
        self.texts = {k: v for k, v in self.texts.items() if k in keep}
        self.get_logger().info(f"following plan {plan.plan_id} (tf={plan.tf:.1f} s)")

    def _step(self) -> None:
        if self.wait_for_plan and self.plan is None and not self.pending:
            self._publish()  # frozen: same state, same stamp, until a plan arrives
            return
        try:
            self._advance()
        except Exception as exc:  # keep publishing whatever goes wrong with one plan
            self.get_logger().error(f"simulation step failed ({exc!r}); dropping the plan")
            self.plan, self.pending = None, []
            self.t_sim += self.h * self.n_sub
        self._publish()

    def _advance(self) -> None:
        while self.pending and self.t_sim >= self.pending[0].stamp:
            self._follow(self.pending.pop(0))
        wind = (self.wind_speed, self.wind_direction)
        tracked = self._tracked_command()
        if self.plan is not None:
            ended = self.t_sim >= self.plan.end
            if ended and not self.stopping:
                then = "held by the tracker" if tracked is not None else "taking the safe state"
                self.get_logger().warning(
                    f"plan {self.plan.plan_id} ended at {self.plan.end:.1f} s with no newer "
                    f"plan: {then}"
                )
            self.stopping = ended
        if self.plan is None:  # no plan yet (wait_for_plan false): the initial actuators
            C = np.tile(self.hold, (self.n_sub, 1))
        elif tracked is not None:  # feedback along the plan (zero-order hold)
            C = np.tile(tracked, (self.n_sub, 1))
        else:  # the plan's own commands, then the safe state (computed on the model)
            C = follow_then_stop(
                self.model,
                self.lim,
                self.x,
                self.a,
                self.plan,
                self.t_sim,
                self.n_sub,
                self.h,
                wind,
            ).commands
        before = (self.plant.x.copy(), self.plant.a.copy())
        sim = self.plant.advance(C)
        if not (np.all(np.isfinite(sim.states)) and np.all(np.isfinite(sim.actuators))):
            self.get_logger().error("simulation diverged; holding the last state")
            self.plant.x, self.plant.a = before
        self.t_sim += self.h * self.n_sub

    def _in_odom_gap(self) -> bool:
        """Whether the injected sensor fault (``odom_gap``) silences the ship now."""
        if self.first_plan_at is None or self.odom_gap[1] <= 0.0:
            return False
        since = self.t_sim - self.first_plan_at - self.odom_gap[0]
        return 0.0 <= since < self.odom_gap[1]

    def _publish(self) -> None:
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=conv.sec_to_stamp(self.t_sim)))
        if self._in_odom_gap():
            return
        measured = self.plant.odometry(self.t_sim)
        # before the first sample is delivered (latency), and while frozen: the start
        stamp, x = measured if measured is not None else (self.t_sim, self.x)
        self.odom_pub.publish(
            conv.state_to_odom(x, stamp, self.map_frame, self.base_frame, self.noise)
        )
        speed, direction = self.plant.wind_reading(self.t_sim)
        self.wind_pub.publish(conv.mmg_wind_to_msg(speed, direction, self.t_sim, self.map_frame))
        cx, cy = self.plant.current_reading(self.t_sim)
        self.current_pub.publish(conv.mmg_current_to_msg(cx, cy, self.t_sim, self.map_frame))
        self.actuators_pub.publish(conv.actuators_to_msg(self.lim.names, self.a, self.t_sim))


def main(args=None) -> int:
    return run_node(MockShipNode, threads=1, args=args)


if __name__ == "__main__":
    sys.exit(main())
