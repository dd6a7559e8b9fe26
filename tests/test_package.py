"""The package as a whole: public names, lazy imports, docs build, lint."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import templan

ROOT = Path(__file__).resolve().parent.parent


def test_public_names_are_importable_and_documented() -> None:
    for name in templan.__all__:
        obj = getattr(templan, name)
        if name != "__version__":
            assert obj.__doc__, f"{name} has no docstring"


def test_lazy_names_resolve() -> None:
    for name, module in templan._LAZY.items():
        expected = getattr(__import__(module, fromlist=[name]), name)
        found = getattr(templan, name)
        # templan.draw is also a callable subpackage: importing it rebinds the name.
        assert found is expected or getattr(found, name, None) is expected
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        templan.nope


def test_import_is_light() -> None:
    """`import templan` loads none of the heavy dependencies."""
    code = (
        "import sys, templan; heavy = {'yaml', 'networkx', 'constraint', 'click', 'matplotlib',"
        " 'pm4py', 'unified_planning', 'py_trees', 'dask'}; print(sorted(heavy & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_version() -> None:
    assert templan.__version__.count(".") == 2


def test_docs_build_strict(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs", reason="the test extra installs mkdocs")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr[-3000:]


def test_ruff_clean() -> None:
    ruff = shutil.which("ruff")
    assert ruff, "the test extra installs ruff"
    result = subprocess.run(
        [ruff, "check", "templan", "tests", "benchmarks"], cwd=ROOT, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-3000:]


def test_the_suite_needs_nothing_outside_the_repository(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """The test data lives in the repository; ../shared is only compared with when present."""
    import conftest
    from test_learn import test_package_copy_of_tester_matches_shared

    assert conftest.TESTER_DEMOS.is_relative_to(ROOT) and conftest.TESTER_DEMOS.is_file()
    for path in (ROOT / "tests").glob("*.py"):
        text = path.read_text()
        if path.name not in ("test_learn.py", "test_package.py", "conftest.py"):
            assert "TEMPLAN_SHARED" not in text and '"shared"' not in text, path.name
    demos = [line.split() for line in conftest.TESTER_DEMOS.read_text().splitlines() if line]
    monkeypatch.setenv("TEMPLAN_SHARED", str(tmp_path / "nonexistent"))
    test_package_copy_of_tester_matches_shared(demos)


def test_a_failing_property_test_is_reported_as_a_failure(tmp_path: Path) -> None:
    # With filterwarnings = ["error"], the warning libcst gives on import (hypothesis
    # loads it to print a failing example) became an INTERNALERROR that hid the failing
    # test and its example (k20aud audit).  Run under this project's pytest settings.
    test = tmp_path / "test_property.py"
    test.write_text(
        "from hypothesis import given, strategies as st\n\n\n"
        "@given(st.integers())\ndef test_small(x):\n    assert x < 5\n"
    )
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-c",
            str(ROOT / "pyproject.toml"),
            "--rootdir",
            str(tmp_path),
            "-p",
            "no:cacheprovider",
            str(test),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert "INTERNALERROR" not in result.stdout + result.stderr
    # the example, shrunk to x=5: "Falsifying example: test_small(x=5)" before
    # hypothesis 6.16x, "Failing test case: test_small(\n    x=5,\n)" since
    assert "1 failed" in result.stdout and re.search(r"\bx=5\b", result.stdout)
