"""Hypothesis profiles: "suite" (the default: few examples, derandomized, no deadline, so a
loaded CI machine neither flakes nor differs run to run) and "long" (`python
tests/fuzz/run_fuzz.py`: LABYRINTH_FUZZ_EXAMPLES random examples, 2000 by default)."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "suite",
    max_examples=40,
    derandomize=True,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "long",
    max_examples=int(os.environ.get("LABYRINTH_FUZZ_EXAMPLES", "2000")),
    derandomize=False,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("LABYRINTH_FUZZ_PROFILE", "suite"))
