"""planner_node and mock_ship_node as separate processes, driven from an rclpy test node.

Order matters (the module shares one planner process): first the planner alone, to check the
rejections that need no solve (no odometry, NaN, outside the port, stale), then the mock ship
joins and a real replan runs while odometry keeps flowing. The planner signs its plans and
the mock ship trusts only its key (docs/ros_interface.md, "Signed plans"); the test node is
the third participant that publishes spoiled and forged plans.
"""

from __future__ import annotations

import json
import math
import time

import pytest
from nav_msgs.msg import Odometry
from rosgraph import LATCHED, Graph, wait_for
from std_msgs.msg import String

from berth_msgs_json import MessageError, Plan, PlanStatus, decode, encode
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions
from berth_planner_py.signing import load_signer, write_key_pair

CLOSE_START = [14.0, 0.2, -2.0, 0.0, 3.14159, 0.0]  # ~17 m from the default goal
N_SEGMENTS = 20
SOLVE_TIMEOUT = 90.0
#: How much longer [s] than the running solve a busy 'replan' call may wait for its answer.
BUSY_SLACK = 3.0


@pytest.fixture(scope="module")
def graph(ros_env, venv_bin, tmp_path_factory):
    for exe in ("berth-planner-node", "berth-mock-ship-node"):
        if not (venv_bin / exe).exists():
            pytest.skip(f"{exe} not installed (pip install -e ros2_ws/src/berth_planner_ros)")
    # compile the node's NLP into the shared cache first (about a minute on a fresh
    # machine), so that the node's own build is a cache hit and the timeouts below hold
    Planner("A", options=PlannerOptions(n_segments=N_SEGMENTS)).prepare()
    g = Graph(ros_env, venv_bin, tmp_path_factory.mktemp("ros_logs"))
    g.keys = write_key_pair(tmp_path_factory.mktemp("planner_keys"))
    try:
        g.start(
            "planner",
            "berth-planner-node",
            f"n_segments:={N_SEGMENTS}",
            f"signing_key:={g.keys[0]}",
        )
        yield g
    finally:
        logs = {name: p.output()[-3000:] for name, p in g.procs.items()}
        g.close()
        for name, text in logs.items():
            print(f"----- {name} log (tail) -----\n{text}")


def _odom(x_enu: float, y_enu: float, stamp) -> Odometry:
    """Test odometry in 'map', stamped ``stamp`` (builtin_interfaces/Time)."""
    msg = Odometry()
    msg.header.frame_id = "map"
    msg.header.stamp = stamp
    msg.child_frame_id = "base_link"
    msg.pose.pose.position.x = x_enu
    msg.pose.pose.position.y = y_enu
    msg.pose.pose.orientation.w = 1.0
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

    def now():
        return graph.node.get_clock().now().to_msg()

    sub_ready = wait_for(lambda: pub.get_subscription_count() >= 2, 10.0)  # planner + test
    assert sub_ready, "the planner never subscribed to odom"
    try:
        pub.publish(_odom(math.nan, 14.0, now()))
        time.sleep(0.5)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "finite" in st.reason, st

        pub.publish(_odom(0.0, 1000.0, now()))  # MMG x0 = 1000 m: far outside the port
        time.sleep(0.5)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "inside the port" in st.reason, st

        # a valid pose (the close start, in ENU), then silence: stale after 2 s (after 2.5 s
        # of it one run on a loaded machine planned: the planner took the pose as fresh)
        pub.publish(_odom(-2.0, 14.0, now()))
        time.sleep(4.0)
        st = _status(graph.replan(10.0)[0])
        assert st.status == "rejected" and "stale" in st.reason, st
    finally:
        graph.node.destroy_publisher(pub)
    assert planner.alive(), planner.output()
    with graph.lock:
        assert graph.plans == [], "no plan may be published after rejections"


def test_replan_plans_while_odometry_flows(graph):
    start = "[" + ", ".join(str(v) for v in CLOSE_START) + "]"
    mock = graph.start(
        "mock_ship",
        "berth-mock-ship-node",
        f"initial_state:={start}",
        "rate:=10.0",
        "wind_speed:=0.3",
        "wind_direction:=0.5",
        f"trusted_keys:={graph.keys[1]}",
    )
    assert wait_for(lambda: graph.odom_count() >= 5, 30.0), mock.output()

    # the planner may match the mock's publisher a moment after this node did: until then
    # it still holds the (stale) test odometry and rejects at once, without a solve
    deadline = time.monotonic() + 15.0
    while True:
        n0 = graph.odom_count()
        resp, duration = graph.replan(SOLVE_TIMEOUT)
        n1 = graph.odom_count()
        st = _status(resp)
        if not (st.status == "rejected" and "stale" in st.reason) or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert resp.success and st.status in ("optimal", "feasible"), st
    assert st.tf is not None and st.tf > 0 and st.plan_id
    # solves take well under a second (warm ones 0.1-0.2 s): measure over up to 20
    # replans until 2 s of solving
    received, solving = n1 - n0, duration
    for _ in range(20):
        if solving >= 2.0:
            break
        n0 = graph.odom_count()
        resp, duration = graph.replan(SOLVE_TIMEOUT)
        received, solving = received + graph.odom_count() - n0, solving + duration
        if _status(resp).status in ("optimal", "feasible"):
            st = _status(resp)  # the plan on 'plan' is the last successful one
    rate = received / solving
    assert solving >= 2.0, f"only {solving:.1f} s of solving to measure over"
    assert rate >= 8.0, f"odometry at {rate:.1f} Hz during {solving:.1f} s of solves"

    assert wait_for(lambda: bool(graph.plans), 10.0), "no Plan arrived on 'plan'"
    with graph.lock:
        plan = decode(graph.plans[-1], Plan)
    assert plan.plan_id == st.plan_id
    assert len(plan.t) == N_SEGMENTS + 1
    assert plan.wind.speed == pytest.approx(0.3) and plan.wind.direction == pytest.approx(0.5)
    assert plan.states.x[0] < CLOSE_START[0] + 1.0  # planned from the ship's odometry
    assert plan.signature is not None  # signed with the planner's key

    assert wait_for(lambda: bool(graph.paths), 10.0), "no Path arrived on 'plan_path'"
    with graph.lock:
        path = graph.paths[-1]
    assert path.header.frame_id == "map" and len(path.poses) == N_SEGMENTS + 1
    # ENU: x_enu = y0, y_enu = x0
    assert path.poses[0].pose.position.x == pytest.approx(plan.states.y[0], abs=1e-6)
    assert path.poses[0].pose.position.y == pytest.approx(plan.states.x[0], abs=1e-6)

    # a late subscriber still gets the plan (transient-local)
    late: list[str] = []
    sub = graph.node.create_subscription(String, "plan", lambda m: late.append(m.data), LATCHED)
    try:
        assert wait_for(lambda: bool(late), 10.0), "late subscriber got no plan"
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
        assert wait_for(lambda: pub.get_subscription_count() >= 2, 10.0)
        pub.publish(String(data='{"schema": "berth_msgs_json/Plan/1", "t": [0, "x"]'))
        pub.publish(String(data=json.dumps({"schema": "berth_msgs_json/Plan/1"})))
        assert wait_for(lambda: "malformed plan" in mock.output(), 10.0), mock.output()
    finally:
        graph.node.destroy_publisher(pub)
    n0 = graph.odom_count()
    time.sleep(1.0)
    assert graph.odom_count() - n0 >= 7, "odometry stopped after a malformed plan"
    assert mock.alive(), mock.output()
    out = mock.output()
    assert "following plan" in out or "starts in" in out, out  # the valid plan is kept


def test_a_replan_storm_gets_every_call_answered_at_once(graph):
    """20 'replan' calls within a second while the ship moves: one solve runs at a time and
    every call that arrives meanwhile is answered at once ('rejected', busy) instead of
    queueing behind the solves (calls went unanswered for over 60 s)."""
    from std_srvs.srv import Trigger

    mock = graph.procs.get("mock_ship")
    if mock is None or not mock.alive():
        pytest.skip("mock ship not running (previous test failed)")
    sent, answered = [], {}

    def done(k):
        return lambda _fut: answered.setdefault(k, time.monotonic())

    futures = []
    for k in range(20):
        sent.append(time.monotonic())
        fut = graph.client.call_async(Trigger.Request())
        fut.add_done_callback(done(k))
        futures.append(fut)
        time.sleep(0.05)
    assert wait_for(lambda: len(answered) == 20, SOLVE_TIMEOUT), f"{len(answered)}/20 answered"
    statuses = [_status(f.result()) for f in futures]
    solves = [s.solve_time for s in statuses if "busy" not in s.reason]
    busy = [k for k, s in enumerate(statuses) if "busy" in s.reason]
    assert solves and busy, [s.reason for s in statuses]
    assert all(statuses[k].status == "rejected" for k in busy)
    # a busy call waits for nothing but the one replan that was running when it arrived:
    # its solve and the work around it (prediction, messages, DDS) that holds the
    # interpreter, up to 1.8 s in the full suite next to a 0.11 s solve; queued behind
    # every solve, calls waited over 60 s
    assert max(answered[k] - sent[k] for k in busy) < max(solves) + BUSY_SLACK
    assert graph.procs["planner"].alive()


def _planner_plans(graph) -> list[Plan]:
    """The plans the planner published (the test node's own publications left out)."""
    out = []
    with graph.lock:
        texts = list(graph.plans)
    for text in texts:
        try:
            plan = decode(text, Plan)
        except MessageError:
            continue
        if not plan.plan_id.startswith("forged"):
            out.append(plan)
    return out


def _followed(mock) -> list[str]:
    """Ids of the plans the mock ship followed, in order."""
    lines = mock.output().splitlines()
    return [ln.split("following plan ")[1].split()[0] for ln in lines if "following plan" in ln]


def test_the_mock_ship_refuses_plans_it_must_not_follow(graph):
    """Copies of the planner's latest plan, each spoiled one way and signed again with the
    planner's own key, published on 'plan' by a third participant: the mock ship refuses
    each naming the field (docs/ros_interface.md, "Plans a follower refuses") and keeps
    following the plan it had. A valid signature does not make a bad plan good."""
    mock = graph.procs.get("mock_ship")
    if mock is None or not mock.alive():
        pytest.skip("mock ship not running (previous test failed)")
    with graph.lock:
        base = json.loads(graph.plans[-1])
    followed = [ln for ln in mock.output().splitlines() if "following plan" in ln]
    spoiled = {
        "ship": {"ship": "B"},  # a plan for another ship
        "checks": {"checks": {**base["checks"], "passed": False}},  # its checks failed
        "actuators.n_bt": {"actuators": {**base["actuators"], "n_bt": [1e6] * len(base["t"])}},
        "stamp": {"stamp": base["stamp"] - 100.0},  # a copy stamped in the past
        "states": {"states": {**base["states"], "x": [v + 100.0 for v in base["states"]["x"]]}},
    }
    signer = load_signer(graph.keys[0])
    pub = graph.node.create_publisher(String, "plan", LATCHED)
    try:
        assert wait_for(lambda: pub.get_subscription_count() >= 2, 10.0)
        for k, (field, change) in enumerate(spoiled.items()):
            plan = Plan.from_dict({**base, **change, "plan_id": f"forged{k}"})
            pub.publish(String(data=encode(signer.sign(plan))))
            words = f"ignoring plan forged{k}: {field}:"
            assert wait_for(lambda w=words: w in mock.output(), 10.0), (field, mock.output())
    finally:
        graph.node.destroy_publisher(pub)
    # it keeps following the planner's own plans (pending ones from the replans before
    # may still start meanwhile), never a spoiled copy
    own = {plan.plan_id for plan in _planner_plans(graph)}
    after = _followed(mock)
    assert after and set(after[len(followed) :]) <= own, (after, own)
    assert mock.alive(), mock.output()


def test_only_plans_signed_by_the_planner_steer_the_ship(graph, tmp_path):
    """A third participant publishes on 'plan' an unsigned plan, one signed by a key the
    ship does not trust, a signed plan altered after signing, and a replay of the planner's
    own latest plan: the mock ship refuses each for its signature and keeps its plan; the
    planner's next plan is still taken. No RTPS packet leaves loopback meanwhile (where
    this machine lets the test capture)."""
    import contextlib

    from netcapture import RtpsCapture, can_capture

    mock = graph.procs.get("mock_ship")
    if mock is None or not mock.alive():
        pytest.skip("mock ship not running (previous test failed)")
    genuine = _planner_plans(graph)[-1]
    base = genuine.to_dict()
    unsigned = {k: v for k, v in base.items() if k != "signature"}
    forger = load_signer(write_key_pair(tmp_path / "forger")[0])
    tampered = {**base, "commands": {**base["commands"], "n_bt": [20.0] * genuine.n_segments}}
    forged = {
        "forged_unsigned": (json.dumps({**unsigned, "plan_id": "forged_unsigned"}), "not signed"),
        "forged_key": (
            encode(forger.sign(Plan.from_dict({**unsigned, "plan_id": "forged_key"}))),
            "not a trusted key",
        ),
        "forged_altered": (
            json.dumps({**tampered, "plan_id": "forged_altered"}),
            "does not match the plan's content",
        ),
        genuine.plan_id: (encode(genuine), "a replay"),
    }
    followed = _followed(mock)
    capture = RtpsCapture() if can_capture() else contextlib.nullcontext()
    pub = graph.node.create_publisher(String, "plan", LATCHED)
    with capture as cap:
        try:
            assert wait_for(lambda: pub.get_subscription_count() >= 2, 10.0)
            for plan_id, (text, why) in forged.items():
                pub.publish(String(data=text))
                words = f"ignoring plan {plan_id}: signature: "
                found = wait_for(lambda w=words: w in mock.output(), 10.0)
                line = [ln for ln in mock.output().splitlines() if words in ln]
                assert found and why in line[-1], (plan_id, mock.output()[-2000:])
        finally:
            graph.node.destroy_publisher(pub)
        resp, _ = graph.replan(SOLVE_TIMEOUT)  # the planner's next plan still steers
        st = _status(resp)
    assert resp.success, st
    taken = (f"following plan {st.plan_id}", f"plan {st.plan_id} starts in")
    assert wait_for(lambda: any(w in mock.output() for w in taken), 10.0), mock.output()
    own = {plan.plan_id for plan in _planner_plans(graph)}
    assert set(_followed(mock)[len(followed) :]) <= own
    assert mock.alive(), mock.output()
    if cap is not None:
        assert cap.interfaces and cap.rtps == 0, (cap.interfaces, cap.rtps, cap.frames)
