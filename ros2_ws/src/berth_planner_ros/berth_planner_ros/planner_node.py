"""ROS 2 node ``berth_planner``: plans berthing trajectories on request.

Subscribes ``odom`` (nav_msgs/Odometry, ENU/FLU, in ``map_frame``; implausible messages are
refused, ``sensing``), ``wind`` (geometry_msgs/Vector3Stamped, true wind velocity in ENU),
``current`` (geometry_msgs/Vector3Stamped, the current's velocity over ground in ENU; none
received: still water), ``actuators`` (sensor_msgs/JointState, the ship's actuator
positions) and ``plan_followed`` (the plan the ship follows: a node restarted
mid-approach plans on from both) and
``berth_goal``; with ``signing_key`` every plan is signed (``signing``) and a followed plan
is taken only with this key's signature; serves ``replan`` (std_srvs/Trigger,
answer: JSON PlanStatus in ``response.message``); publishes ``plan`` (std_msgs/String JSON
Plan, reliable + transient-local, depth 1), ``plan_path`` (nav_msgs/Path, ENU) and
``diagnostics``.

A managed (lifecycle) node like Nav2's servers: ``configure`` builds the NLP, ``activate``
opens ``replan`` and the publishers, ``deactivate``/``cleanup`` release them; ``autostart``
(default true) walks it to active by itself. Transitions by label on
``berth_planner/change_state`` (lifecycle_msgs/ChangeState).

The solve runs in its own mutually exclusive callback group on a MultiThreadedExecutor, so
odometry, wind and current keep being received while the NLP is being solved.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry, Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from berth_msgs_json import MessageError, Plan, PlanStatus, decode, encode
from berth_planner_py.closed_loop import CURRENT_WINDOW, REPLAN_ITERATIONS, WIND_WINDOW
from berth_planner_py.disturbances import CurrentEstimator, WindEstimator
from berth_planner_py.domain import domain_vertices
from berth_planner_py.errors import InputError
from berth_planner_py.following import (
    active_plan,
    actuators_at,
    check_plan_is_for,
    distance_from_plan,
    predict,
    schedule,
    stitched_start,
)
from berth_planner_py.plan_message import from_message, to_message
from berth_planner_py.planner import Planner
from berth_planner_py.port import DockingPose, default_port
from berth_planner_py.port_geojson import load_port
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.problem.request import check_start_speed
from berth_planner_py.recovery import (
    APPROACH_RECOMPUTATIONS,
    RECOMPUTATIONS,
    check_recomputations,
    recompute,
)
from berth_planner_py.sensing import ShipClock
from berth_planner_py.ships.model import environment
from berth_planner_py.signing import PlanSigner, PlanVerifier, load_signer, verifier_of
from berth_planner_py.tracking import PlanTracker, TrackingLaw, predict_tracked
from berth_planner_py.trajectory import PlanResult, Trajectory, WarmStart

from . import conversions as conv
from .params import declare
from .runtime import run_node

#: Node-clock seconds between periodic replans after one that failed (replan_period else).
RETRY_PERIOD = 2.0
#: A replan whose plan would start more than this many wall seconds (x the clock rate) in
#: the past is discarded: the ship followed its old plan meanwhile, away from that start.
MAX_LATE = 3.0
#: Wall seconds ahead of the odometry the node's first plan starts when the ship is
#: already under way (about a cold solve in the pond; x the clock rate).
FIRST_LEAD_UNDER_WAY = 2.0
#: Requests of 'replan' queued while the executor is busy (a solve holds the interpreter).
SERVICE_QUEUE = 100
STATUS_LEVELS = {"optimal": 0, "feasible": 1, "infeasible": 2, "failed": 2, "rejected": 1}


@dataclass(frozen=True)
class OdomSample:
    state: tuple[float, ...]  # MMG, lab order
    stamp: float  # s, header stamp (receipt time when the header is empty)
    received: float  # s, node clock at receipt
    wall: float = math.nan  # s, steady clock (time.monotonic) at receipt


def service_qos() -> QoSProfile:
    """'replan': reliable, volatile, a queue of SERVICE_QUEUE requests. The default depth
    of 10 dropped requests of a storm while a solve held the interpreter."""
    return QoSProfile(
        depth=SERVICE_QUEUE,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def latched_qos() -> QoSProfile:
    """Reliable, transient-local, depth 1: late subscribers get the last valid plan."""
    return QoSProfile(
        depth=1,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


class PlannerNode(LifecycleNode):
    """Managed node: ``configure`` loads ship and port and builds the NLP (the slow part,
    once), ``activate`` opens ``replan`` and the periodic timer and enables the publishers,
    ``deactivate`` closes them, ``cleanup`` releases subscriptions, publishers and the NLP.
    With ``autostart`` (default) the node walks itself to active when it starts spinning."""

    def __init__(self) -> None:
        super().__init__("berth_planner")

        def p(name, default, description, bounds=None):
            return declare(self, name, default, description, bounds)

        self.autostart = p("autostart", True, "configure and activate by itself at start")
        self.ship = p(
            "ship",
            "A",
            "ship: 'A', 'B', 'A_full', 'B_full' or a ship YAML file (a froude_scale file: "
            "the ship at another scale, docs/scaling.md)",
        )
        self.port_file = p(
            "port",
            "",
            "port GeoJSON file (docs/port_format.md) or a built-in port's name; '' = the pond",
        )
        self.berth = p("berth", "", "name of the port's berth to go to; '' = its only berth")
        self.n_segments = p("n_segments", 30, "number of shooting segments of the NLP", (2, 400))
        self.saturation_profile = p(
            "saturation_profile",
            "",
            "actuator envelope the planner may use: 'paper' (the paper's artificial "
            "saturation), 'full' (the hardware ranges) or another profile of the ship file; "
            "'' = the ship file's default",
        )
        self.horizon = p(
            "horizon",
            0.0,
            "longest plan, s (the tf bound of every solve); 0 = 2.5 s x n_segments x 4, "
            "stretched for long routes",
            (0.0, 2000.0),
        )
        self.max_solve_time = p(
            "max_solve_time",
            60.0,
            "wall-time bound of a plan call while the ship waits for its first plan (its "
            "clock stands still), s; a ship under way gets replan_solve_time",
            (0.1, 3600.0),
        )
        self.replan_solve_time = p(
            "replan_solve_time",
            15.0,
            "wall-time bound of a plan call while the ship is under way (it follows a valid "
            "plan, or the node has none for it), s",
            (0.1, 3600.0),
        )
        self.replan_iterations = p(
            "replan_iterations",
            REPLAN_ITERATIONS,
            "bound on the iterations of each solve of a replan while the ship follows a "
            "valid plan (one that does not converge in it leaves the ship on its plan and "
            "is retried); 0 = no bound",
            (0, 10000),
        )
        self.recomputations = p(
            "recomputations",
            ",".join(APPROACH_RECOMPUTATIONS),
            "while the node has no plan to follow and its cold plan fails, its retries "
            "(RETRY_PERIOD apart) try these recomputations in turn, then the cold plan "
            "again (comma-separated, from " + ", ".join(RECOMPUTATIONS) + "; '' = the cold "
            "plan only; docs/nlp.md, 'Recomputations')",
        )
        self.replan_period = p(
            "replan_period",
            0.0,
            "s between automatic replans (at most RETRY_PERIOD = 2 s "
            "after one that failed); 0 = only on request",
            (0.0, 3600.0),
        )
        self.map_frame = p(
            "map_frame", "map", "ENU frame of plan_path, and of the odom and berth_goal it takes"
        )
        self.stale_timeout = p(
            "stale_odom_timeout",
            2.0,
            "odometry older than this is stale (s, node clock; also the steady clock x "
            "the clock rate, which runs on when /clock stops)",
            (0.0, 3600.0),
        )
        self.lead_time = p(
            "lead_time",
            -1.0,
            "s ahead of the odometry stamp a plan starts (the ship follows "
            "its current plan meanwhile); < 0: 1.3 x the longest of the "
            "last three successful replans, at most replan_solve_time "
            "(in node-clock seconds: x the clock rate under use_sim_time)",
            (-1.0, 3600.0),
        )
        self.first_lead_time = p(
            "first_lead_time",
            -1.0,
            "lead time of the node's first plan when lead_time < 0, s; < 0: 0 while the "
            "ship's clock stands still (waiting for a plan), FIRST_LEAD_UNDER_WAY = 2 s "
            "wall x the clock rate while it runs (e.g. a planner restarted mid-approach)",
            (-1.0, 3600.0),
        )
        self.tracked = p(
            "ship_tracks_plans",
            True,
            "the ship tracks its plans with feedback (the plan_tracker node, "
            "docs/tracking.md): a replan's start is predicted with the same tracking law; "
            "false: with the plans' commands in open loop",
        )
        self.wind_window = p(
            "wind_window",
            -1.0,
            "s (ship clock) of wind readings whose mean is the wind a request freezes "
            "(docs/disturbances.md, 'What the planner freezes'); 0 = the latest reading; "
            "< 0: WIND_WINDOW = 30 s x sqrt(the ship's Froude ratio)",
            (-1.0, 3600.0),
        )
        self.current_window = p(
            "current_window",
            -1.0,
            "s (ship clock) of current readings whose mean is the current a request freezes "
            "(docs/disturbances.md, 'What the planner freezes'); 0 = the latest reading; "
            "< 0: CURRENT_WINDOW = 30 s x sqrt(the ship's Froude ratio)",
            (-1.0, 3600.0),
        )
        self.signing_key = p(
            "signing_key",
            "",
            "Ed25519 private key PEM file: plans are signed with it (docs/ros_interface.md, "
            "'Signed plans'); '' = unsigned plans",
        )
        self.planner: Planner | None = None
        self._signer: PlanSigner | None = None
        self._own_key: PlanVerifier | None = None  # the signer's key, for plan_followed
        # the plans published, as a follower switches between them (following.schedule)
        self._published: list[Trajectory] = []
        self._last_valid: Trajectory | None = None  # the plan the ship follows
        self._warm: WarmStart | None = None  # the last solution, to warm-start from
        self._tracker: PlanTracker | None = None  # with ship_tracks_plans
        self._laws: dict[str, TrackingLaw] = {}  # of the plans in _published, by plan id
        self._lost: tuple[str, ...] = ()  # actuators the plan tracker found lost
        self._lock = threading.Lock()
        self._odom: OdomSample | None = None
        self._wind: tuple[float, float] = (0.0, 0.0)
        self._wind_estimate: WindEstimator | None = None  # made with the planner
        self._current: tuple[float, float] = (0.0, 0.0)  # still water until measured
        self._current_estimate: CurrentEstimator | None = None
        self.replans = 0
        self._last_request = -math.inf
        self._last_failed = False  # the last periodic replan found no valid plan
        self._solves: deque[float] = deque(maxlen=3)  # wall s, successful replans only
        self._first_solve: float | None = None  # wall s, the first (cold) plan
        # (wall s, stamp s) of recent odometry: the rate of the ship's clock (use_sim_time)
        self._odom_times: deque[tuple[float, float]] = deque(maxlen=50)
        self._ship_clock = ShipClock()  # refuses implausible odometry stamps
        # the ship's reported actuator positions (model units, limits order) and their
        # receipt time (node clock): the start of a plan made without a plan of our own
        self._actuators: tuple[np.ndarray, float] | None = None
        self._refusals: dict[str, int] = {}  # refused measurements per topic
        self._refusal_diag = -math.inf  # wall s of the last refusal diagnostic
        self._io = MutuallyExclusiveCallbackGroup()
        self._solve_group = MutuallyExclusiveCallbackGroup()
        # 'replan' calls run beside a solve, so that one arriving while busy is answered
        # at once; ``_solving`` lets one solve run at a time
        self._service_group = ReentrantCallbackGroup()
        self._solving = threading.Lock()
        self._solve_started = 0.0  # wall s (monotonic) of the running solve
        self._closing = False  # destroy_node was called: a running solve publishes nothing
        self._subs: list = []
        self._pubs: list = []
        self._service = None
        self._timer = None
        # wall-clock timers: they must fire while a simulated clock (use_sim_time) is
        # frozen, e.g. by a mock ship that waits for the first plan
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.autostart:
            self._boot = self.create_timer(
                0.0, self._autostart, callback_group=self._solve_group, clock=self._steady
            )

    def destroy_node(self) -> None:
        """Destroy the node; a solve still running (e.g. at Ctrl-C) then ends quietly."""
        self._closing = True
        super().destroy_node()

    # -- lifecycle ------------------------------------------------------------------
    def _autostart(self) -> None:
        self.destroy_timer(self._boot)
        if self.trigger_configure() == TransitionCallbackReturn.SUCCESS:
            self.trigger_activate()

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            options = PlannerOptions(
                n_segments=int(self.n_segments),
                max_solve_time=float(self.max_solve_time),
                saturation_profile=self.saturation_profile or None,
                horizon=float(self.horizon) or None,
            ).validated()
            recomputations = check_recomputations(str(self.recomputations))
            port = load_port(self.port_file) if self.port_file else default_port()
            goal = port.berth(self.berth or None).pose
            signer = load_signer(self.signing_key) if self.signing_key else None
            planner = Planner(ship=self.ship, port=port, options=options, goal=goal)
            t = planner.prepare()
        except Exception as exc:  # a bad ship name or options: stay unconfigured, say why
            self.get_logger().error(f"configure failed: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.planner = planner
        self._recomputations = recomputations
        self._next_attempt = 0  # 0: the cold plan, k: recomputation k-1 (no plan to follow)
        self._tracker = PlanTracker(planner.model, planner.limits) if self.tracked else None
        self._lost = ()
        window = float(self.wind_window)
        if window < 0.0:
            window = WIND_WINDOW * math.sqrt(planner.model.params.froude_ratio)
        current_window = float(self.current_window)
        if current_window < 0.0:
            current_window = CURRENT_WINDOW * math.sqrt(planner.model.params.froude_ratio)
        with self._lock:
            self._wind_estimate = WindEstimator(window)
            self._current_estimate = CurrentEstimator(current_window)
        self._signer = signer
        self._own_key = verifier_of(signer) if signer is not None else None
        if signer is None:
            self.get_logger().warning("plans are not signed: any participant could steer")
        self.get_logger().info(
            f"NLP for ship {self.ship} in port {planner.port.name!r} with N={self.n_segments} "
            f"built in {t:.1f} s"
        )
        io = self._io
        self._subs = [
            self.create_subscription(Odometry, "odom", self._on_odom, 10, callback_group=io),
            self.create_subscription(Vector3Stamped, "wind", self._on_wind, 10, callback_group=io),
            self.create_subscription(
                Vector3Stamped, "current", self._on_current, 10, callback_group=io
            ),
            self.create_subscription(
                PoseStamped, "berth_goal", self._on_goal, 10, callback_group=io
            ),
            self.create_subscription(
                JointState, "actuators", self._on_actuators, 10, callback_group=io
            ),
            self.create_subscription(
                String, "plan_followed", self._on_followed, latched_qos(), callback_group=io
            ),
            self.create_subscription(
                JointState, "lost_actuators", self._on_lost, latched_qos(), callback_group=io
            ),
        ]
        pub = self.create_lifecycle_publisher
        self.markers_pub = pub(MarkerArray, "port_markers", latched_qos())
        self.plan_pub = pub(String, "plan", latched_qos())
        self.path_pub = pub(Path, "plan_path", latched_qos())
        self.diag_pub = pub(DiagnosticArray, "diagnostics", 10)
        self._pubs = [self.markers_pub, self.plan_pub, self.path_pub, self.diag_pub]
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        ret = super().on_activate(state)  # enables the lifecycle publishers
        self._service = self.create_service(
            Trigger,
            "replan",
            self._on_replan,
            qos_profile=service_qos(),
            callback_group=self._service_group,
        )
        if self.replan_period > 0.0:
            # poll often: plan as soon as odometry first arrives, then every period
            self._timer = self.create_timer(
                min(0.5, float(self.replan_period)),
                self._on_timer,
                callback_group=self._solve_group,
                clock=self._steady,
            )
        self._publish_markers()
        if self._last_valid is not None:  # re-activated: the last valid plan is still the plan
            self.plan_pub.publish(String(data=self._plan_text(self._last_valid)))
        self.get_logger().info(
            "active: serving 'replan'"
            + (f", replanning every {self.replan_period:g} s" if self._timer is not None else "")
        )
        return ret

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close_service()
        self.get_logger().info("inactive: 'replan' closed")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close_service()
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _close_service(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = None
        if self._service is not None:
            self.destroy_service(self._service)
            self._service = None

    def _release(self) -> None:
        for sub in self._subs:
            self.destroy_subscription(sub)
        for p in self._pubs:
            self.destroy_lifecycle_publisher(p)
        self._subs, self._pubs = [], []
        with self._lock:
            self._odom, self._actuators = None, None
            self._ship_clock = ShipClock()
        self.planner = None  # the NLP and its solvers go with it, and its plans
        self._wind_estimate = None
        self._current_estimate = None
        self._published, self._last_valid, self._warm = [], None, None

    # -- inputs -------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_odom(self, msg) -> None:
        """Odometry in ``map_frame``, stamped on a plausible ship clock (``sensing``); a
        refused message changes nothing and is reported on ``diagnostics``."""
        now, wall = self._now(), time.monotonic()
        stamp = conv.stamp_to_sec(msg.header.stamp)
        try:
            if stamp <= 0.0:
                raise InputError("header.stamp", "empty: the ship's clock is unknown")
            state = conv.odom_to_state(msg, self.map_frame)
            with self._lock:
                new_clock = self._ship_clock.check(stamp, wall)
        except InputError as exc:
            self._refuse("odom", str(exc))
            return
        with self._lock:
            restarted = new_clock and self._odom is not None
            if new_clock:
                self._odom_times.clear()  # the old clock's rate says nothing of this one
            if restarted:  # plans made on the old clock cannot be placed on this one
                old = self._odom.stamp
                self._published, self._warm = [], None
                # a simulated node clock went back with it: replan now, not a period
                # after a request made on the old clock
                self._last_request = -math.inf
            self._odom = OdomSample(state, stamp, now, wall)
            self._odom_times.append((wall, stamp))
        if restarted:
            self.get_logger().warning(
                f"the ship's clock restarted at {stamp:.3f} s (it was at {old:.3f} s): "
                "plans made on the old clock are dropped"
            )

    def _on_actuators(self, msg) -> None:
        """The ship's actuator positions (sensor_msgs/JointState, model units): the start
        of a plan made while the node has no plan of its own (after a restart)."""
        pl = self.planner
        if pl is None:
            return
        lim = pl.limits
        try:
            a = conv.msg_to_actuators(msg, lim.names, lim.phys_lo, lim.phys_hi)
        except InputError as exc:
            self._refuse("actuators", str(exc))
            return
        with self._lock:
            self._actuators = (np.array(a), self._now())

    def _on_followed(self, msg) -> None:
        """The plan the ship reports it follows. A node without plans of its own (started
        again while the ship is under way) predicts the ship along it and starts its first
        solve from it; otherwise its own plans say as much."""
        pl = self.planner
        if pl is None:
            return
        try:
            message = decode(msg.data, Plan)
            if self._own_key is not None:  # only a plan of our key (e.g. before a restart)
                self._own_key.check(message)
            plan = from_message(message)
            check_plan_is_for(plan, pl.model.name, pl.limits.names)
        except (MessageError, InputError) as exc:
            self._refuse("plan_followed", str(exc))
            return
        with self._lock:
            if self._published:
                return
            self._published = [plan]
            self._warm = WarmStart.from_trajectory(plan, pl.limits.names)
        self.get_logger().info(
            f"the ship follows plan {plan.plan_id} (not made by this node): planning on from it"
        )

    def _on_lost(self, msg) -> None:
        """The actuators the plan tracker found not to follow their commands
        (sensor_msgs/JointState, their names; latched): every request from now on plans
        without them (``PlanRequest.lost_actuators``), the node predicts the ship with the
        tracking law without them, and a periodic replan comes at once. A name the ship
        lacks refuses the message."""
        pl = self.planner
        if pl is None:
            return
        try:
            pinned = pl.limits.pinned(msg.name)  # ValueError naming one the ship lacks
        except ValueError as exc:
            self._refuse("lost_actuators", f"name: {exc}")
            return
        lost = tuple(n for n in pl.limits.names if n in msg.name)
        with self._lock:
            if lost == self._lost:
                return
            self._lost = lost
            if self._tracker is not None:
                self._tracker = PlanTracker(pl.model, pinned)
                self._laws = {}
            self._last_request = -math.inf
        self.get_logger().warning(
            f"lost actuators: {', '.join(lost) or 'none'}; planning without them"
        )

    def _refuse(self, topic: str, reason: str) -> None:
        """Count a refused message on ``topic``; log and diagnose at most once a second."""
        self._refusals[topic] = self._refusals.get(topic, 0) + 1
        wall = time.monotonic()
        if wall - self._refusal_diag < 1.0:
            return
        self._refusal_diag = wall
        self.get_logger().warning(f"refusing a message on '{topic}': {reason}")
        if self.planner is None or not self.diag_pub.is_activated:
            return
        values = {"refused": self._refusals[topic]}
        stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(
            conv.diagnostic(
                f"berth_planner: {topic}",
                f"ship {self.ship}",
                1,
                f"refused: {reason}",
                values,
                stamp,
            )
        )

    def _on_wind(self, msg) -> None:
        self._on_reading("wind", conv.wind_msg_to_mmg, msg)

    def _on_current(self, msg) -> None:
        self._on_reading("current", conv.current_msg_to_mmg, msg)

    def _on_reading(self, topic: str, convert, msg) -> None:
        """A ``wind`` or ``current`` reading: refused with a diagnostic when implausible,
        else added to its estimate (``_<topic>_estimate``), whose mean over the window is
        what requests freeze (``_<topic>``)."""
        try:
            value = convert(msg, self.map_frame)
        except InputError as exc:
            self._refuse(topic, str(exc))
            return
        stamp = conv.stamp_to_sec(msg.header.stamp)
        with self._lock:
            estimate = getattr(self, f"_{topic}_estimate")
            if estimate is not None:
                estimate.add(stamp, *value)
                value = estimate.estimate()
            setattr(self, f"_{topic}", value)

    def _on_goal(self, msg) -> None:
        """A new docking pose (ENU): used by the next replan; the markers follow it. A pose
        whose ship domain would not fit in the water is refused (the old goal stays)."""
        try:
            x0, y0, psi = conv.pose_msg_to_goal(msg, self.map_frame)
            if not all(math.isfinite(v) for v in (x0, y0, psi)):
                raise InputError("pose.position", "non-finite values")
        except InputError as exc:
            self._refuse("berth_goal", str(exc))
            return
        try:
            with self._lock:
                self.planner.set_goal(DockingPose(x0, y0, psi))
                self._warm = None  # a new goal: start from the linear guess
        except InputError as exc:
            self._refuse("berth_goal", str(exc))  # the reason gives the pose
            return
        self.get_logger().info(f"berth goal set to x0={x0:.2f} y0={y0:.2f} psi={psi:.3f}")
        self._publish_markers()

    def _publish_markers(self) -> None:
        g = self.planner.goal
        dom = domain_vertices(self.planner.dom, g.x, g.y, g.psi, 0.0, 0.0)
        port = self.planner.port
        berths = [(b.pose.x, b.pose.y, b.pose.psi) for b in port.berths]
        markers = conv.port_markers(port.water, (g.x, g.y, g.psi), dom, self.map_frame, berths)
        self.markers_pub.publish(markers)

    # -- planning -------------------------------------------------------------------
    def _on_replan(self, request, response):
        try:
            status = self.replan()
        except Exception as exc:  # an exception here would stop the executor: answer instead
            if not self._closing:
                self.get_logger().error(f"replan failed: {exc!r}")
            status = PlanStatus(
                plan_id="",
                status="failed",
                solve_time=0.0,
                tf=None,
                reason=f"internal error: {exc}",
            )
        response.success = status.status in ("optimal", "feasible")
        response.message = encode(status)
        return response

    def _on_timer(self) -> None:
        with self._lock:
            has_odom = self._odom is not None
        if self.planner is None:  # cleaned up while the timer was due
            return
        never = self._last_valid is None
        # after a failed replan the ship follows an ageing plan: try again soon
        period = min(self.replan_period, RETRY_PERIOD) if self._last_failed else self.replan_period
        if not has_odom or (not never and self._now() - self._last_request < period):
            return
        if self._solving.locked():
            return  # a 'replan' call is solving: the next poll tries again
        if never and self.ship_under_way() and self._running_clock()[0] < 1.0:
            return  # under way: measure the clock rate first, the first lead needs it
        try:
            st = self.replan()
        except Exception as exc:
            if not self._closing:  # a solve that outlived the node (Ctrl-C) just ends
                self.get_logger().error(f"periodic replan failed: {exc!r}")
        else:
            self._last_failed = st.status not in ("optimal", "feasible")

    def replan(self) -> PlanStatus:
        """Plan from the latest odometry with the wind and current frozen now; never raises,
        never waits: while another replan runs it answers ``rejected`` (busy) at once."""
        if not self._solving.acquire(blocking=False):
            busy = time.monotonic() - self._solve_started
            return self._reject(
                f"busy: a replan started {busy:.1f} s ago is running (its plan goes to "
                "'plan', its status to 'diagnostics')"
            )
        try:
            self._solve_started = time.monotonic()
            return self._replan()
        finally:
            self._solving.release()

    def _replan(self) -> PlanStatus:
        with self._lock:
            odom, wind, current = self._odom, self._wind, self._current
        now = self._now()
        self.replans += 1
        if self.planner is None:
            return self._reject("the node is not configured")
        if odom is None:
            return self._reject("no odometry received yet on 'odom'")
        age = self.odometry_age(odom, now)
        if age > self.stale_timeout:
            return self._reject(
                f"odometry is stale: last message {age:.1f} s ago "
                f"(limit {self.stale_timeout:.1f} s)"
            )
        self._last_request = now
        self._drop_plans_left_behind(odom)
        t0 = time.perf_counter()
        lead = 0.0
        warm = self._warm
        following = warm is not None  # a plan to follow and warm-start from
        try:
            req, lead = self._request(odom, wind, current)
            budget = self._solve_budget(following)
            bounded = following and self.replan_iterations > 0
            iterations = int(self.replan_iterations) if bounded else None
            tracked = self._tracker is not None
            if following:
                res = self.planner.plan(
                    req, warm, time_budget=budget, tracked=tracked, iteration_budget=iterations
                )
            else:
                res = self._plan_without_plan(req, tracked, budget)
        except Exception as exc:  # the node must survive any solver failure
            self.get_logger().error(f"planner raised: {exc!r}")
            res = PlanResult("failed", f"planner error: {exc}", solve_time=time.perf_counter() - t0)
        if res.ok:  # a rejection took no solve, a timeout says nothing about the next one
            self._warm = res.warm_start  # a late plan too: it warm-starts the retry
            wall = time.perf_counter() - t0  # the solver's cost; the lead scales it
            late = self.lateness(odom.stamp + lead)
            if following:
                self._solves.append(wall)  # a late plan too: the next lead grows
            else:
                self._first_solve = wall
            if following and late > MAX_LATE * self.clock_rate():
                # the ship has followed its plan past this one's start for too long: its
                # state is no longer the start this plan was made for. Keep the plan it
                # follows (the solution still warm-starts the retry, RETRY_PERIOD later)
                res = PlanResult(
                    "failed",
                    f"discarded: the plan would start {late:.1f} s "
                    f"in the past (limit {MAX_LATE:g} s x clock rate; solve "
                    f"{wall:.1f} s, lead {lead:.1f} s); the ship keeps its plan",
                    solve_time=res.solve_time,
                    iterations=res.iterations,
                    stats=res.stats,
                )
            elif lead > 0.0 and late > 0.0:
                self.get_logger().warning(
                    f"the plan starts {late:.1f} s in the past: the solve took {wall:.1f} s "
                    f"(wall), the lead was {lead:.1f} s (node clock)"
                )
        return self._publish_result(res)

    def _solve_budget(self, following: bool) -> float | None:
        """Wall-time bound [s] of a plan call: ``replan_solve_time`` for a ship under way
        (``following`` a valid plan, or with its clock running: a planner restarted
        mid-approach, plans dropped as left behind), which moves on while the solve runs;
        None (``max_solve_time``) for one waiting for its first plan."""
        under_way = following or self.ship_under_way()
        return float(self.replan_solve_time) if under_way else None

    def _plan_without_plan(self, req, tracked: bool, budget: float | None) -> PlanResult:
        """A plan with nothing to warm-start from: the cold plan, or after it failed the
        next of ``recomputations`` (``recovery.recompute``), one per call, so that each
        retry keeps the bound of one solve; after the last, the cold plan again. Each
        solve is bounded by ``budget`` [s, wall] (None: ``max_solve_time``)."""
        k = self._next_attempt % (len(self._recomputations) + 1)
        if k == 0:
            res = self.planner.plan(req, None, time_budget=budget, tracked=tracked)
        else:
            name = self._recomputations[k - 1]
            res = recompute(self.planner, req, name, time_budget=budget)
            res.reason = f"recomputation {name}: {res.reason}"
        if res.status != "rejected":  # a rejection took no solve: the same attempt next
            self._next_attempt = 0 if res.ok else k + 1
        return res

    def odometry_age(self, odom: OdomSample, now: float) -> float:
        """Seconds (node clock) since ``odom`` arrived, judged also on the steady clock x
        the clock rate: a simulated clock that stops (its source died) stops the node
        clock too, and would keep old odometry fresh for ever."""
        steady = (time.monotonic() - odom.wall) * self.clock_rate()
        return max(now - odom.received, steady if math.isfinite(steady) else 0.0)

    def lateness(self, start: float) -> float:
        """How long ago [s, the ship's clock] a plan starting at ``start`` (odometry stamp
        time) started: the ship's clock now is the latest odometry stamp plus the time since
        it arrived. Stamps may be offset from the node clock (a mock ship's clock stands
        still until the first plan), so the node clock is not compared with stamps."""
        with self._lock:
            latest = self._odom
        if latest is None:
            return 0.0
        return latest.stamp + (self._now() - latest.received) - start

    def clock_rate(self) -> float:
        """Seconds of the odometry's clock per wall second over the recent messages while
        that clock runs (1 in real time; the time scale of a simulated clock; 1 until 1 s of
        running odometry exists). Messages with a repeated stamp (a mock ship holding its
        clock until the first plan) do not count."""
        wall, ship = self._running_clock()
        if wall < 1.0:
            return 1.0
        return float(np.clip(ship / wall, 0.01, 100.0))

    def _running_clock(self) -> tuple[float, float]:
        """Wall and ship-clock seconds over the recent odometry while its stamps advanced."""
        with self._lock:
            T = np.array(self._odom_times, float).reshape(-1, 2)
        dw, ds = np.diff(T[:, 0]), np.diff(T[:, 1])
        running = ds > 0.0
        return float(dw[running].sum()), float(ds[running].sum())

    def ship_under_way(self) -> bool:
        """The ship's clock runs (its last two odometry stamps differ): it moves on, plan or
        not (a mock ship waiting for its first plan holds its clock)."""
        with self._lock:
            T = list(self._odom_times)
        return len(T) >= 2 and T[-1][1] > T[-2][1]

    def lead(self) -> float:
        """Node-clock seconds ahead of the odometry stamp the next plan starts. Solve
        durations and their cap ``replan_solve_time`` are wall time (what the solver costs);
        the lead is that time on the ship's clock (x the clock rate: a faster-than-real-time
        /clock moves the ship further while the same solve runs)."""
        if self.lead_time >= 0.0:
            return float(self.lead_time)
        if self._solves or self._first_solve is not None:
            recent = max(self._solves) if self._solves else self._first_solve
            wall = min(max(1.3 * recent, 1.0), float(self.replan_solve_time))
            return wall * self.clock_rate()
        if self.first_lead_time >= 0.0:
            return float(self.first_lead_time)
        # the node's first plan: a ship under way (a planner restarted mid-approach) moves
        # on while it is solved; a ship waiting for its first plan does not
        return FIRST_LEAD_UNDER_WAY * self.clock_rate() if self.ship_under_way() else 0.0

    def _request(self, odom: OdomSample, wind, current):
        """The request for ``lead`` seconds after the odometry stamp (and that lead), in the
        frozen ``wind`` (speed m/s, rad) and ``current`` (c_x, c_y m/s, MMG earth): the
        state predicted along the plans the ship follows meanwhile (or with neutral
        actuators before the node has a plan of its own: the ship's reported ones, held); a
        tracked ship's start is stitched to its plan when near it
        (``following.stitched_start``)."""
        pl = self.planner
        try:  # a measured state no prediction can start from: the request says why
            if not all(math.isfinite(v) for v in odom.state):
                raise InputError("start", "not finite")
            check_start_speed(odom.state)
        except InputError:
            req = pl.request(
                odom.state, *wind, stamp=odom.stamp, current=current, lost_actuators=self._lost
            )
            return req, 0.0
        lead = max(self.lead(), 0.0)
        env = environment(wind, current)
        plans = self._published
        if plans:  # from the one followed at the odometry stamp on
            plans = plans[active_plan(plans, odom.stamp) :]
        if plans and self._tracker is not None:
            laws = [self._law(p) for p in plans]
            a0 = self._reported_actuators()
            if a0 is None:  # none reported: where the plan followed has them
                a0 = actuators_at(plans[0], pl.limits.names, odom.stamp)
            x, a = predict_tracked(
                pl.model, pl.limits, odom.state, a0, odom.stamp, lead, plans, laws, env
            )
            t0 = odom.stamp + lead
            followed = plans[active_plan(plans, t0)]
            ratio = pl.model.params.froude_ratio
            x, a, _ = stitched_start(followed, pl.limits.names, t0, x, a, ratio)
        else:
            hold = self.ship_actuators()
            x, a = predict(pl.model, pl.limits, odom.state, odom.stamp, lead, plans, hold, env)
        stamp = odom.stamp + lead
        req = pl.request(
            x, *wind, stamp=stamp, start_actuators=a, current=current, lost_actuators=self._lost
        )
        return req, lead

    def _law(self, plan: Trajectory) -> TrackingLaw:
        """The tracking law of ``plan`` (as the plan tracker builds it), built once; laws
        of plans no longer in ``_published`` are forgotten."""
        law = self._laws.get(plan.plan_id)
        if law is None:
            law = self._tracker.law(plan)
            keep = {p.plan_id for p in self._published}
            self._laws = {k: v for k, v in self._laws.items() if k in keep}
            self._laws[plan.plan_id] = law
        return law

    def _drop_plans_left_behind(self, odom: OdomSample) -> None:
        """Forget the plans (and the warm start) when the ship is more than one ship length
        from where its plan has it at the odometry stamp (moved by a tug, a simulator
        reset): its plan no longer predicts it, and as a warm start it cost 8-15 s of
        solve where a cold one takes about 1 s (measured by the soak, docs/studies.md)."""
        with self._lock:
            plans = self._published
            if not plans or not all(math.isfinite(v) for v in odom.state):
                return
            plan = plans[active_plan(plans, odom.stamp)]
            off = distance_from_plan(plan, odom.stamp, odom.state)
            if off <= self.planner.L:
                return
            self._published, self._warm = [], None
        self.get_logger().warning(
            f"the ship is {off:.1f} m from its plan {plan.plan_id}: planning from scratch"
        )

    def _plan_text(self, traj: Trajectory) -> str:
        """The JSON of ``traj``'s Plan message, signed with ``signing_key`` if given."""
        msg = to_message(traj)
        return encode(msg if self._signer is None else self._signer.sign(msg))

    def ship_actuators(self) -> np.ndarray:
        """The actuator positions the ship last reported on ``actuators`` (model units),
        if within ``stale_odom_timeout``; else those a plan starts from when none are known
        (``Planner.default_actuators``, as a mock ship starts)."""
        reported = self._reported_actuators()
        return reported if reported is not None else self.planner.default_actuators()

    def _reported_actuators(self) -> np.ndarray | None:
        """The ship's last reported actuator positions, None if older than
        ``stale_odom_timeout`` or never reported."""
        with self._lock:
            reported = self._actuators
        if reported is not None and self._now() - reported[1] <= self.stale_timeout:
            return reported[0].copy()
        return None

    def _publish_result(self, res: PlanResult) -> PlanStatus:
        plan_id, tf, status, reason = "", None, res.status, res.reason
        if self._closing:  # the node is gone: nothing to publish with
            why = f"{reason}; not published: the node shut down"
            return PlanStatus(
                plan_id="",
                status=status,
                solve_time=max(res.solve_time, 0.0),
                tf=res.tf if res.ok else None,
                reason=why,
            )
        traj = res.trajectory
        if res.ok and traj is not None:
            try:
                text = self._plan_text(traj)
            except MessageError as exc:
                status, reason = "failed", f"plan did not validate: {exc}"
            else:
                self.plan_pub.publish(String(data=text))
                self._last_valid = traj
                self._published = schedule(self._published[-3:], traj)
                self.path_pub.publish(conv.plan_to_path(traj, self.map_frame))
                plan_id, tf = traj.plan_id, traj.tf
        init = res.stats.get("init") if res.stats else None
        st = PlanStatus(
            plan_id=plan_id,
            status=status,
            solve_time=max(res.solve_time, 0.0),
            tf=tf,
            reason=reason,
            iterations=int(res.iterations),
            init=init,
        )
        text = f"replan: {st.status} ({st.reason}) solve={st.solve_time:.2f} s tf={tf}"
        if st.status in ("optimal", "feasible"):
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        self._diagnose(st)
        return st

    def _reject(self, reason: str) -> PlanStatus:
        st = PlanStatus(plan_id="", status="rejected", solve_time=0.0, tf=None, reason=reason)
        self.get_logger().warning(f"replan rejected: {reason}")
        self._diagnose(st)
        return st

    def _diagnose(self, st: PlanStatus) -> None:
        if self.planner is None or self._closing:  # cleaned up or gone: no publisher left
            return
        last = self._last_valid
        values = {
            "status": st.status,
            "reason": st.reason,
            "plan_id": st.plan_id,
            "solve_time": f"{st.solve_time:.3f}",
            "tf": "" if st.tf is None else f"{st.tf:.3f}",
            "replans": str(self.replans),
            "last_valid_plan": "" if last is None else last.plan_id,
        }
        level = STATUS_LEVELS.get(st.status, 2)
        message = f"{st.status}: {st.reason}"
        stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(
            conv.diagnostic(
                "berth_planner: plan", f"ship {self.ship}", level, message, values, stamp
            )
        )


def main(args=None) -> int:
    return run_node(PlannerNode, threads=3, args=args)


if __name__ == "__main__":
    sys.exit(main())
