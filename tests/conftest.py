"""Shared fixtures and options: --runslow, --update-golden.

No test is skipped: a test whose full size is slow scales its work with the
``runslow`` or ``deep`` fixture, so the default run checks the same thing on
smaller inputs and ``--runslow`` checks the full sizes.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parent.parent
#: The TESTER demos as shipped in the package.  The suite needs nothing outside
#: the repository: ``test_learn.py::test_package_copy_of_tester_matches_shared``
#: also compares this copy with ``../shared/data`` (or ``$TEMPLAN_SHARED``) when present.
TESTER_DEMOS = ROOT / "templan" / "data" / "tester_demos.txt"

#: Depth of the deep-chain tests in the default run: ten times the default recursion
#: limit and above CPython's C recursion limit, so that any recursion on tree depth
#: fails; with --runslow they run at DEEP_SLOW (the depth style.md asks for).
DEEP, DEEP_SLOW = 10_000, 100_000

settings.register_profile(
    "ci", derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--runslow", action="store_true", default=False, help="run slow tests")
    parser.addoption(
        "--update-golden", action="store_true", default=False, help="rewrite golden files"
    )


@pytest.fixture(scope="session")
def tester_demos() -> list[list[str]]:
    """The three TESTER demos, read from the package's copy at test time."""
    return [line.split() for line in TESTER_DEMOS.read_text().splitlines() if line.strip()]


@pytest.fixture(scope="session")
def runslow(request: pytest.FixtureRequest) -> bool:
    """Whether --runslow was given: tests that scale their work with it run the full size."""
    return bool(request.config.getoption("--runslow"))


@pytest.fixture(scope="session")
def deep(request: pytest.FixtureRequest) -> int:
    """How deep the deep-chain tests go: 10,000, or 100,000 with --runslow."""
    return DEEP_SLOW if request.config.getoption("--runslow") else DEEP


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    return bool(request.config.getoption("--update-golden"))
