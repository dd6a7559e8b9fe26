"""benchmarks/bench_java.py: what it does without the author's code, and its one-line fix."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_java  # noqa: E402


def test_without_a_checkout_it_says_how_and_skips() -> None:
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_java.py")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "skipped" in done.stdout and "github.com/leoRoss/PQTree" in done.stdout


def test_a_folder_that_is_not_a_checkout_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match=r"holds no PQTree\.java"):
        bench_java.build(tmp_path, tmp_path / "out", fixed=False)


def test_the_fix_goes_after_the_absorbing_call_and_only_there(tmp_path: Path) -> None:
    """A stand-in OrderedNode.java (not the author's file): the fix lands once, in place."""
    checkout = tmp_path / "checkout"
    package = checkout / "src" / "contiguityTree"
    package.mkdir(parents=True)
    (package / "PQTree.java").write_text("package contiguityTree;\n")
    body = "class OrderedNode {\n" + bench_java.FIX_AFTER + "}\n"
    (package / "OrderedNode.java").write_text(body)
    with pytest.raises((subprocess.CalledProcessError, FileNotFoundError)):
        bench_java.build(checkout, tmp_path / "out", fixed=True)  # the stand-in does not compile
    copied = (tmp_path / "out" / "src" / "contiguityTree" / "OrderedNode.java").read_text()
    assert copied == body.replace(bench_java.FIX_AFTER, bench_java.FIX_AFTER + bench_java.FIX)
    assert (package / "OrderedNode.java").read_text() == body  # the checkout is untouched
    (package / "OrderedNode.java").write_text("class OrderedNode {}\n")
    with pytest.raises(SystemExit, match="the fix does not apply"):
        bench_java.build(checkout, tmp_path / "again", fixed=True)
