"""Hypothesis profiles of the property and fuzz tests (docs/studies.md, "Fuzzing"):
``ci`` (the default, what ``make test`` runs: a few hundred inputs per test) and ``fuzz``
(``make fuzz``: 2000 per test, over 10,000 per group of decoders and of ROS callbacks).
Choose with ``BERTH_HYPOTHESIS_PROFILE=fuzz`` (loaded here, when pytest collects this
folder)."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

COMMON = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("ci", max_examples=150, **COMMON)
settings.register_profile("fuzz", max_examples=2000, **COMMON)
settings.load_profile(os.environ.get("BERTH_HYPOTHESIS_PROFILE", "ci"))
