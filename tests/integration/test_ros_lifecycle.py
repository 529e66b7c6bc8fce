"""The planner node is a managed node: with autostart off it waits unconfigured, and the
standard lifecycle services walk it through configure / activate / deactivate / cleanup,
opening and closing ``replan`` as Nav2's servers do."""

from __future__ import annotations

import pytest
from lifecycle_msgs.srv import ChangeState, GetState
from rosgraph import Graph, wait_for

from berth_msgs_json import PlanStatus, decode
from berth_planner_py.planner import Planner
from berth_planner_py.problem import PlannerOptions

N_SEGMENTS = 20


@pytest.fixture()
def manual(ros_env, venv_bin, tmp_path):
    if not (venv_bin / "berth-planner-node").exists():
        pytest.skip("berth-planner-node not installed")
    Planner("A", options=PlannerOptions(n_segments=N_SEGMENTS)).prepare()  # cache hit later
    g = Graph(ros_env, venv_bin, tmp_path)
    try:
        g.start("planner", "berth-planner-node", f"n_segments:={N_SEGMENTS}", "autostart:=false")
        yield g
    finally:
        log = g.procs["planner"].output()[-3000:]
        g.close()
        print(f"----- planner log (tail) -----\n{log}")


def _call(client, request, timeout: float = 60.0):
    assert client.wait_for_service(timeout_sec=30.0), f"{client.srv_name} never appeared"
    fut = client.call_async(request)
    assert wait_for(fut.done, timeout), f"{client.srv_name} did not answer"
    return fut.result()


def _state(client, attempts: int = 3) -> str:
    """The node's state label. get_state is asked again when it does not answer in 20 s
    (it changes nothing): one suite run lost a first answer, the node's log empty."""
    for _ in range(attempts):
        assert client.wait_for_service(timeout_sec=30.0), f"{client.srv_name} never appeared"
        fut = client.call_async(GetState.Request())
        if wait_for(fut.done, 20.0):
            return fut.result().current_state.label
        client.remove_pending_request(fut)
    raise AssertionError(f"{client.srv_name} did not answer {attempts} times")


def _transition(client, label: str) -> bool:
    req = ChangeState.Request()
    req.transition.label = label
    return _call(client, req).success


def _serves_replan(g: Graph) -> bool:
    names = g.node.get_service_names_and_types_by_node("berth_planner", "/")
    return any(name == "/replan" for name, _ in names)


def test_lifecycle_transitions_open_and_close_replan(manual):
    g = manual
    get = g.node.create_client(GetState, "berth_planner/get_state")
    change = g.node.create_client(ChangeState, "berth_planner/change_state")
    assert _state(get) == "unconfigured"
    assert not g.client.wait_for_service(timeout_sec=1.0)  # no replan before activation

    assert _transition(change, "configure")
    assert _state(get) == "inactive"
    assert "built in" in g.procs["planner"].output()  # configure built the NLP
    assert not g.client.wait_for_service(timeout_sec=1.0)

    assert _transition(change, "activate")
    assert _state(get) == "active"
    assert g.client.wait_for_service(timeout_sec=10.0) and _serves_replan(g)
    resp, _ = g.replan(10.0)  # no odometry yet: a clear rejection, not a crash
    st = decode(resp.message, PlanStatus)
    assert st.status == "rejected" and "no odometry" in st.reason

    assert _transition(change, "deactivate")
    assert _state(get) == "inactive"
    assert wait_for(lambda: not _serves_replan(g), 10.0), "replan still offered"
    assert _transition(change, "cleanup")
    assert _state(get) == "unconfigured"
    assert not _transition(change, "activate")  # not allowed from unconfigured
    assert g.procs["planner"].alive()


def test_an_unknown_ship_leaves_the_node_up_and_unconfigured(ros_env, venv_bin, tmp_path):
    """(Parameters out of range end the node: test_bad_inputs.py.)"""
    if not (venv_bin / "berth-planner-node").exists():
        pytest.skip("berth-planner-node not installed")
    g = Graph(ros_env, venv_bin, tmp_path)
    try:  # an unknown ship: configure fails, the node stays up and says why
        proc = g.start("planner", "berth-planner-node", "ship:=Z")
        assert wait_for(lambda: "configure failed" in proc.output(), 30.0), proc.output()
        assert "ship" in proc.output() and proc.alive()
    finally:
        g.close()
