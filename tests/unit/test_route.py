"""The guide route: from the start along its heading, then the shortest water route."""

from __future__ import annotations

import math

import numpy as np
import shapely

from berth_planner_py.port import default_goal, default_port
from berth_planner_py.route import guide_route


def test_guide_route_turns_from_the_start_heading_and_stays_in_the_water():
    port, g = default_port(), default_goal()
    start = (28.8, 0.29, 0.0, 0.0, math.pi / 2, 0.0)  # paper case 6's position, heading +y0
    route = guide_route(port, start, (g.x, g.y), beam=0.49)
    np.testing.assert_allclose(route[0], [28.8, 0.0])
    np.testing.assert_allclose(route[-1], [g.x, g.y])
    first = route[1] - route[0]
    assert abs(math.atan2(first[1], first[0]) - math.pi / 2) < math.radians(20)  # leaves ahead
    assert port.water.buffer(1e-6).contains(shapely.LineString(route))
    # after the turn it is a shortest route: no longer than twice the straight distance
    length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
    assert length < 2.0 * math.hypot(28.8 - g.x, 0.0 - g.y)
