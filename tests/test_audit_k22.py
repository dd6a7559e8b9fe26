"""Regression tests for what the k22aud audit found (hostile input, a newcomer's first hour).

Each test failed before its fix; see CHANGELOG.md (found by the k22aud audit).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from test_cli import run


@pytest.mark.parametrize(
    "args",
    [
        ("domain", "plans"),
        ("domain", "count"),
        ("domain", "sample"),
        ("domain", "next"),
        ("domain", "best"),
        ("teach",),
    ],
)
def test_budget_error_names_the_domain_file(args: tuple[str, ...]) -> None:
    """Only `domain count` named the file when its budget ran out; plans, sample,
    next, best and teach said 'plans stopped after 2 states' about no file."""
    result = run(*args, "--max-states", "1", "robot_kitting")
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("templan: error: robot_kitting: "), lines[0]
    assert "stopped after" in lines[0] and "--max-states 10" in lines[0]
