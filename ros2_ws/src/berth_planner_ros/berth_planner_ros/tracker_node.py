"""ROS 2 node ``plan_tracker``: feedback along the plan the ship follows (docs/tracking.md).

The planner plans; this node keeps the ship on the plan between replans, the way a
controller server runs next to a planner server. It builds a tracking law
(``tracking.PlanTracker``: time-varying LQR along the plan, station keeping at its end)
for each plan on ``plan``, tracks the one the ship reports on ``plan_followed``, and for
each ``odom`` message publishes ``actuator_commands`` (sensor_msgs/JointState: ``name`` the
actuator names, ``position`` the commands in model units, ``header.stamp`` the odometry
stamp they are for, ``header.frame_id`` the id of the plan they track). With
``trusted_keys`` it takes only plans signed by one of those keys (the follower checks
their sequence). Past a plan's end it holds the ship at the berth, or stops it where it
is outside the berth zone (where the hold is an equilibrium); elsewhere it publishes
nothing, and the ship takes its own safe state. The law's integral action
(``tracking.IntegralAction``) is this node's state, carried across odometry messages and
plans, reset when the ship's clock goes back. With ``observer`` (default) the law is fed
the odometry filtered on the ship model (``observer.StateObserver``: the messages'
covariance as their noise, the reported actuator positions, the followed plan's wind
and current), not the raw odometry. Bad messages are refused with a diagnostic; the
node keeps its laws.
"""

from __future__ import annotations

import math
import sys
import time
from collections import OrderedDict

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from berth_msgs_json import MessageError, Plan, decode
from berth_planner_py.actuators import WATCH_WINDOW, ActuatorWatch
from berth_planner_py.errors import InputError
from berth_planner_py.following import check_plan_is_for
from berth_planner_py.observer import StateObserver
from berth_planner_py.plan_message import from_message
from berth_planner_py.ships import build_model
from berth_planner_py.signing import PlanVerifier, load_verifier
from berth_planner_py.simulate import limits
from berth_planner_py.tracking import IntegralAction, PlanTracker, TrackingLaw
from berth_planner_py.trajectory import VALID_STATUSES, Trajectory

from . import conversions as conv
from .params import declare
from .planner_node import latched_qos
from .runtime import run_node

#: Longest odometry interval [s, ship clock] the tracker's integral is advanced over
#: (after a dropout the error was not there all the time).
MAX_INTEGRATION_STEP = 1.0

#: Tracking laws kept (the followed plan, and plans that start later).
LAWS_KEPT = 4

#: Earlier commands the ship may still be applying when the actuator watch judges it: a
#: command answers an odometry message and can reach the ship after its next step
#: (measured over DDS on two loaded cores: healthy actuators were flagged at once
#: without this allowance).
WATCH_DELAY = 2


class PlanTrackerNode(Node):
    def __init__(self) -> None:
        super().__init__("plan_tracker")

        def p(name, default, description, bounds=None):
            return declare(self, name, default, description, bounds)

        ship = p("ship", "A", "ship: 'A', 'B', 'A_full', 'B_full' or a ship YAML file")
        profile = p(
            "saturation_profile",
            "",
            "the planner's actuator envelope ('paper', 'full', ...; the planner node's "
            "parameter of the same name): rudder angles are clipped to it; '' = the ship "
            "file's default",
        )
        self.map_frame = p("map_frame", "map", "ENU frame of the odom it takes")
        step = p(
            "law_step",
            0.0,
            "s between the tracking law's gains (plan clock); 0 = tracking.TRACK_STEP "
            "(x sqrt of the ship's scale)",
            (0.0, 60.0),
        )
        trusted = p(
            "trusted_keys",
            "",
            "PEM file of the Ed25519 public keys whose signed plans are tracked "
            "(docs/ros_interface.md, 'Signed plans'); '' = any plan",
        )
        filtered = p(
            "observer",
            True,
            "commands from the odometry filtered on the ship model (observer.py; the "
            "messages' covariance as their noise); false = from the raw odometry",
        )
        self.verifier: PlanVerifier | None = load_verifier(trusted) if trusted else None
        model = build_model(ship, profile or None)
        self.observer = StateObserver(model, np.zeros(6)) if filtered else None
        self.lim = limits(model)
        self.tracker = PlanTracker(model, self.lim, step or None)
        self.ship = model.name
        self.laws: OrderedDict[str, TrackingLaw] = OrderedDict()
        self.plans: dict[str, Trajectory] = {}  # of the kept laws, to rebuild them
        self.followed: str | None = None  # plan id the ship reports it follows
        self.actuators = None  # the ship's reported positions (model units)
        self.actuators_stamp = -math.inf  # their stamp [s, ship clock]
        self.refused: dict[str, int] = {}
        self.commands_pub = self.create_publisher(JointState, "actuator_commands", 10)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.lost_pub = self.create_publisher(JointState, "lost_actuators", latched_qos())
        self.integral = IntegralAction()  # carried across odometry and plans
        self.last_stamp: float | None = None  # of the last odometry a command came from
        self.last_command: np.ndarray | None = None
        ratio = model.params.froude_ratio
        self.watch = ActuatorWatch(self.lim, WATCH_WINDOW * math.sqrt(ratio), WATCH_DELAY)
        self.create_subscription(String, "plan", self._on_plan, latched_qos())
        self.create_subscription(String, "plan_followed", self._on_followed, latched_qos())
        self.create_subscription(JointState, "actuators", self._on_actuators, 10)
        self.create_subscription(Odometry, "odom", self._on_odom, 10)
        self.get_logger().info(
            f"tracking plans of ship {self.ship} (law step {self.tracker.step:g} s)"
        )
        if self.verifier is None:
            self.get_logger().warning("trusted_keys is '': any plan on 'plan' is tracked")

    def _law_of(self, text: str, topic: str) -> TrackingLaw | None:
        """The tracking law of the Plan JSON ``text`` (built once per plan id), or None
        when the plan is refused (diagnostic naming the field)."""
        try:
            message = decode(text, Plan)
            if self.verifier is not None:
                self.verifier.check(message)
            plan = from_message(message)
            check_plan_is_for(plan, self.ship, self.lim.names)
            if plan.status not in VALID_STATUSES:
                raise InputError("status", f"{plan.status!r}, not one a ship may follow")
            if plan.plan_id in self.laws:
                return self.laws[plan.plan_id]
            t0 = time.perf_counter()
            law = self.tracker.law(plan)
        except (MessageError, InputError) as exc:
            self._refuse(topic, str(exc))
            return None
        except Exception as exc:  # a plan no law can be built for must not end the node
            self._refuse(topic, f"no tracking law: {exc!r}")
            return None
        self.laws[plan.plan_id] = law
        self.plans[plan.plan_id] = plan
        while len(self.laws) > LAWS_KEPT:
            self.plans.pop(self.laws.popitem(last=False)[0], None)
        self.get_logger().info(
            f"law for plan {plan.plan_id} built in {time.perf_counter() - t0:.2f} s"
        )
        return law

    def _on_plan(self, msg: String) -> None:
        self._law_of(msg.data, "plan")

    def _on_followed(self, msg: String) -> None:
        law = self._law_of(msg.data, "plan_followed")
        if law is not None:
            if law.plan_id != self.followed:  # the ship applied that plan's own commands
                self.watch.restart()  # until this node's for it came
            self.followed = law.plan_id
            self.laws.move_to_end(law.plan_id)

    def _on_actuators(self, msg: JointState) -> None:
        try:
            self.actuators = conv.msg_to_actuators(
                msg, self.lim.names, self.lim.phys_lo, self.lim.phys_hi
            )
            # an unstamped report counts as of the latest odometry
            stamp = conv.stamp_to_sec(msg.header.stamp)
            latest = self.last_stamp if self.last_stamp is not None else -math.inf
            self.actuators_stamp = stamp if stamp > 0.0 else latest
        except InputError as exc:
            self._refuse("actuators", str(exc))

    def _on_odom(self, msg: Odometry) -> None:
        law = self.laws.get(self.followed) if self.followed else None
        if law is None or self.actuators is None:
            return
        try:
            x = conv.odom_to_state(msg, self.map_frame)
            if not all(math.isfinite(v) for v in x):
                raise InputError("pose, twist", f"a state that is not finite: {x}")
            noise = conv.odom_noise(msg) if self.observer is not None else None
        except InputError as exc:
            self._refuse("odom", str(exc))
            return
        stamp = conv.stamp_to_sec(msg.header.stamp)
        if self.observer is not None:
            x = self._filtered(stamp, x, noise)
        if self.last_stamp is not None and stamp < self.last_stamp:  # a ship that restarted
            self.integral.reset()
        # the integral runs over the odometry's own time steps, at most MAX_INTEGRATION_STEP
        dt = 0.0
        if self.last_stamp is not None:
            dt = min(max(stamp - self.last_stamp, 0.0), MAX_INTEGRATION_STEP)
        # across a gap in the odometry, or with actuator reports older than
        # MAX_INTEGRATION_STEP, the watch has nothing to judge the actuators by: it starts
        # again
        gap = self.last_stamp is None or stamp - self.last_stamp > MAX_INTEGRATION_STEP
        if gap or self.actuators_stamp < stamp - MAX_INTEGRATION_STEP:
            self.watch.restart()
        self.last_stamp = stamp
        if self.last_command is not None:
            for name in self.watch.update(stamp, self.actuators, self.last_command, dt):
                self._actuator_fault(name, stamp)
        c = self.integral.command(law, stamp, x, self.actuators, dt)
        self.last_command = c
        if c is None:
            return  # past the plan's end and not holdable: the ship's safe state
        out = conv.actuators_to_msg(self.lim.names, c, stamp)
        out.header.frame_id = law.plan_id
        self.commands_pub.publish(out)

    def _filtered(self, stamp: float, x, noise) -> np.ndarray:
        """The observer's estimate at ``stamp`` from the measured state ``x`` with the
        message's ``noise``, predicted with the ship's latest actuator report (as of this
        odometry when it has no stamp) in the followed plan's wind and current."""
        obs = self.observer
        obs.set_noise(noise)
        reported = self.actuators_stamp if math.isfinite(self.actuators_stamp) else stamp
        obs.actuators(min(reported, stamp), self.actuators)
        return obs.update(stamp, x, self.plans[self.followed].environment)

    def _actuator_fault(self, name: str, stamp: float) -> None:
        """An actuator that does not follow the commands (``actuators.ActuatorWatch``):
        an ERROR on ``diagnostics`` and in the log; the laws are built again without it
        (``ActuatorLimits.pinned``), and every actuator found so far goes out on
        ``lost_actuators`` (latched), for the planner to plan without them. The tracking
        goes on."""
        text = f"actuator {name} does not follow its commands (t={stamp:.1f} s)"
        self.get_logger().error(text)
        self.diag_pub.publish(
            conv.diagnostic(
                "plan_tracker: actuators",
                f"ship {self.ship}",
                2,
                text,
                {"faulty": ",".join(self.watch.flagged)},
                self.get_clock().now().to_msg(),
            )
        )
        lost = [n for n in self.lim.names if n in self.watch.flagged]
        self.tracker = PlanTracker(self.tracker.model, self.lim.pinned(lost), self.tracker.step)
        for plan_id in list(self.laws):
            try:
                self.laws[plan_id] = self.tracker.law(self.plans[plan_id])
            except Exception as exc:  # a plan no law can be built for must not end the node
                del self.laws[plan_id]
                self.plans.pop(plan_id, None)
                self._refuse("plan", f"no tracking law without {', '.join(lost)}: {exc!r}")
        msg = JointState(name=lost)
        msg.header.stamp = conv.sec_to_stamp(stamp)
        self.lost_pub.publish(msg)

    def _refuse(self, topic: str, text: str) -> None:
        """Count, log and diagnose a refused message on ``topic``."""
        self.refused[topic] = self.refused.get(topic, 0) + 1
        self.get_logger().warning(f"refused on '{topic}': {text}")
        values = {"refused": self.refused[topic]}
        self.diag_pub.publish(
            conv.diagnostic(
                f"plan_tracker: {topic}",
                f"ship {self.ship}",
                1,
                text,
                values,
                self.get_clock().now().to_msg(),
            )
        )


def main(args=None) -> int:
    return run_node(PlanTrackerNode, threads=1, args=args)


if __name__ == "__main__":
    sys.exit(main())
