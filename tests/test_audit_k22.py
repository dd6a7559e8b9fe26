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


def test_output_to_a_special_file_says_why(tmp_path: Path) -> None:
    """-o /proc/version said 'No such file or directory' of a file that exists
    (the temporary file beside it could not be made): the reason names the folder."""
    import os

    if os.path.isfile("/proc/version"):  # Linux: the real thing
        result = run("learn", "series1", "-o", "/proc/version")
        assert result.exit_code == 2
        assert result.stderr == (
            "templan: error: /proc/version: cannot write it: the folder /proc takes no new "
            "files (No such file or directory: a special file system such as /proc or /sys?)\n"
        )
    missing = tmp_path / "nowhere" / "m.json"
    result = run("learn", "series1", "-o", str(missing))
    assert result.exit_code == 2
    assert result.stderr == (
        f"templan: error: {missing}: cannot write it: the folder {missing.parent} does not exist\n"
    )


def test_write_that_cannot_make_its_temporary_file_names_the_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import os

    from templan._io import write_text

    real_open = os.open

    def refuse(path: str, flags: int, mode: int = 0o777) -> int:
        if path.endswith(".templan.tmp"):
            raise OSError(errno.EACCES, "Permission denied", path)
        return real_open(path, flags, mode)

    monkeypatch.setattr(os, "open", refuse)
    with pytest.raises(PermissionError) as err:
        write_text(tmp_path / "m.json", "x")
    assert err.value.filename.endswith("m.json")
    assert err.value.strerror == (
        f"cannot write it: no permission to create a file in the folder {tmp_path} "
        "(Permission denied)"
    )
    assert ".templan.tmp" not in str(err.value)
    assert list(tmp_path.iterdir()) == []
