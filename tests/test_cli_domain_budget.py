"""The domain commands: budgets, several files, uniform samples that stream."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from click.testing import CliRunner

from templan.cli import cli

ROOT = Path(__file__).resolve().parent.parent
TEA = str(ROOT / "domains" / "tea" / "domain.yaml")
KITTING = str(ROOT / "domains" / "robot_kitting" / "domain.yaml")


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_domain_count_one_and_several_files() -> None:
    assert run("domain", "count", TEA) == (0, "24\n", "")
    code, out, _ = run("domain", "count", TEA, KITTING)
    assert code == 0
    assert out.splitlines() == [f"{TEA}: 24", f"{KITTING}: 60"]
    code, out, _ = run("domain", "count", "--json", TEA, KITTING)
    assert '"count": 60' in out


def test_budget_runs_out_in_one_line_with_exit_code_2() -> None:
    code, out, err = run("domain", "count", "--max-states", "3", KITTING)
    assert code == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"templan: error: {KITTING}: count stopped after")
    assert "--max-states 30" in lines[0]
    code, _, err = run("domain", "next", "--max-states", "2", KITTING)
    assert code == 2
    assert "planning stopped" in err and "--max-states" in err
    code, _, err = run("domain", "plans", "--max-states", "2", KITTING)
    assert code == 2 and "stopped" in err
    code, _, err = run("domain", "sample", "--max-states", "2", KITTING)
    assert code == 2 and "stopped" in err


def test_max_seconds_nan_is_a_usage_error() -> None:
    # 'nan' passed the range check and the library's ValueError was an internal error,
    # exit 3 with a traceback (found by the k20aud audit).
    for command in (["domain", "count"], ["domain", "sample"], ["teach"]):
        code, out, err = run(*command, "--max-seconds", "nan", TEA)
        assert (code, out) == (2, "") and "Traceback" not in err
        assert "Invalid value for '--max-seconds': 'nan' is not a number of seconds" in err
    assert run("domain", "count", "--max-seconds", "inf", TEA)[:2] == (0, "24\n")


def test_zero_means_no_limit() -> None:
    assert run("domain", "count", "--max-states", "0", "--max-seconds", "0", TEA)[:2] == (0, "24\n")


def test_domain_sample_draws_valid_plans_reproducibly() -> None:
    from templan.domain import load_domain

    domain = load_domain(TEA)
    code, out, _ = run("domain", "sample", TEA, "-n", "20", "--seed", "7")
    assert code == 0
    plans = [tuple(line.split()) for line in out.splitlines()]
    assert len(plans) == 20
    assert all(domain.validate(p) for p in plans)
    assert run("domain", "sample", TEA, "-n", "20", "--seed", "7")[1] == out
    code, out, _ = run("domain", "sample", "--json", TEA, "-n", "2", "--seed", "1")
    assert code == 0 and out.startswith("[")


def test_domain_sample_streams_into_head() -> None:
    """A huge -n stops at once when the reader goes away (first line comes first)."""
    code = f"{sys.executable} -m templan domain sample {KITTING} -n 100000000 --seed 1 | head -n 2"
    done = subprocess.run(
        ["bash", "-c", "set -o pipefail; " + code],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert len(done.stdout.splitlines()) == 2
    assert done.returncode == 141  # SIGPIPE through pipefail: templan stopped quietly
    assert "Traceback" not in done.stderr
