"""Writing a user's file safely: the one place where templan writes files.

:func:`write_text` (and :func:`write_bytes`) replace the file at a path
with new content so that a reader sees either the old file or the new one,
never half of one, and so that what is at the path stays what the user
made it:

- a symbolic link is followed: its target is replaced, the link stays;
- a FIFO, a device (``/dev/stdout``, ``/dev/null``) or anything else that
  is not a regular file is written to directly (renaming a file over it
  would replace it by a regular file);
- a regular file with other hard links is rewritten in place, so that
  every name keeps seeing the same file (not atomic: the price of links);
- otherwise the content goes to a temporary file beside the target
  (a fresh unique name, never ``<target>.tmp``), is flushed with
  ``fsync``, takes the old file's permission bits (a new file gets
  ``0o666`` less the umask, as ``open`` gives), and is renamed over the
  target; the directory is synced too;
- on any error, and on SIGINT, SIGTERM or SIGHUP during the write, the
  temporary file is removed (the signal then does what it would have done);
- an ``OSError`` names the user's path, not the temporary file, and says
  that writing failed (``out.json: cannot write it: No space left on
  device``).

:func:`refuse_inputs` refuses an output path that is one of the command's
inputs, comparing ``os.stat`` device and inode numbers, so a symbolic link
or a hard link to an input is caught as well as the same name.
"""

from __future__ import annotations

import errno
import os
import secrets
import signal
import stat
import threading
from collections.abc import Iterable
from typing import Any

from .errors import TemplanError, shorten

__all__: list[str] = []  # internal module


class OverwriteError(TemplanError, ValueError):
    """An output path is one of the inputs: writing it would destroy that input.

    Attributes
    ----------
    path : str
        The output path as given.
    input : str
        The input it is (the same file, through a link or not).
    """

    def __init__(self, path: str, input: str, option: str = ""):
        self.path = path
        self.input = input
        said = f"{option} {shorten(path, 200)}" if option else shorten(path, 200)
        what = "itself" if os.path.abspath(path) == os.path.abspath(input) else input
        super().__init__(
            f"{said} would overwrite {shorten(what, 200)}, an input of this command; "
            "choose another output file"
        )


def refuse_inputs(path: str | None, inputs: Iterable[str | None], option: str = "") -> None:
    """Raise :class:`OverwriteError` if `path` is the same regular file as an input.

    ``"-"``, ``None`` and inputs that are not files (a model given as
    notation, say) are skipped; so are FIFOs and devices, which are not
    destroyed by writing (``/dev/stdin`` and ``/dev/stdout`` are often the
    same terminal).

    Examples
    --------
    >>> import os, pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     demos = os.path.join(tmp, "demos.txt")
    ...     _ = pathlib.Path(demos).write_text("a b\\n")
    ...     os.symlink(demos, os.path.join(tmp, "link.txt"))
    ...     try:
    ...         refuse_inputs(os.path.join(tmp, "link.txt"), [demos], "-o")
    ...     except OverwriteError as err:
    ...         print("refused")
    refused
    """
    if path is None or path == "-":
        return
    try:
        out = os.stat(path)
    except (OSError, ValueError):  # nothing there yet (or an unusable name): no clash
        return
    if not stat.S_ISREG(out.st_mode):
        return
    for given in inputs:
        if given is None or given == "-":
            continue
        try:
            st = os.stat(given)
        except (OSError, ValueError):
            continue
        if (st.st_dev, st.st_ino) == (out.st_dev, out.st_ino):
            raise OverwriteError(path, given, option)


def write_text(path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8") -> None:
    """Replace the content of `path` by `text`, safely (see the module docstring).

    Raises
    ------
    OSError
        If the file cannot be written; its ``filename`` is `path` and its
        message says what failed.
    """
    write_bytes(path, text.encode(encoding))


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace the content of `path` by `data`, safely (see the module docstring).

    Examples
    --------
    >>> import os, pathlib, stat, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     target = pathlib.Path(tmp, "model.json")
    ...     _ = target.write_text("old")
    ...     target.chmod(0o600)
    ...     os.symlink(target, os.path.join(tmp, "link.json"))
    ...     write_bytes(os.path.join(tmp, "link.json"), b"new")
    ...     print(target.read_text(), oct(stat.S_IMODE(target.stat().st_mode)),
    ...           os.path.islink(os.path.join(tmp, "link.json")), sorted(os.listdir(tmp)))
    new 0o600 True ['link.json', 'model.json']
    """
    shown = os.fspath(path)
    if not shown:  # realpath('') is the current folder: "Is a directory", naming nothing
        raise FileNotFoundError(errno.ENOENT, "cannot write it: the file name is empty", "''")
    try:
        target = os.path.realpath(shown)  # follow symbolic links to the file itself
        try:
            st: os.stat_result | None = os.stat(target)
        except FileNotFoundError:
            st = None
        if st is not None and (not stat.S_ISREG(st.st_mode) or st.st_nlink > 1):
            _write_in_place(target, data)
            return
        _replace(target, data, st)
    except OSError as err:
        raise _named(err, shown) from None


def _named(err: OSError, path: str) -> OSError:
    """`err` again, naming the user's `path` (not a temporary file) and the failure."""
    reason = err.strerror or str(err)
    return type(err)(err.errno or 0, f"cannot write it: {reason}", shorten(path, 200))


def _write_in_place(target: str, data: bytes) -> None:
    """Write into the existing file (a FIFO, a device, a file with hard links)."""
    flags = os.O_WRONLY | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(target, flags)
    try:
        if stat.S_ISREG(os.fstat(fd).st_mode):
            os.ftruncate(fd, 0)
        _write_all(fd, data)
        if stat.S_ISREG(os.fstat(fd).st_mode):
            os.fsync(fd)
    finally:
        os.close(fd)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        written = os.write(fd, view)
        view = view[written:]


def _replace(target: str, data: bytes, old: os.stat_result | None) -> None:
    """Write a temporary file beside `target`, sync it, rename it over `target`.

    The new file takes the permission bits (and, where allowed, the owner)
    of the `old` one.
    """
    directory, name = os.path.split(target)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    tmp = os.path.join(directory, f".{name[:100]}.{secrets.token_hex(6)}.templan.tmp")
    with _CleanupOnSignal(tmp):
        try:
            fd = os.open(tmp, flags, 0o666)  # the kernel applies the umask: no os.umask() call
        except OSError as err:
            raise _no_new_file(err, directory or ".") from None
        try:
            try:
                if old is not None:
                    os.fchmod(fd, stat.S_IMODE(old.st_mode))
                    _keep_owner(fd, old)
                _write_all(fd, data)
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, target)
        except BaseException:
            _unlink(tmp)
            raise
    _sync_directory(directory)


def _no_new_file(err: OSError, directory: str) -> OSError:
    """Why no temporary file could be made in `directory`, in words.

    The error of ``os.open`` names the temporary file, which the user never
    asked for: ``-o /proc/version`` said "No such file or directory" of a
    file that exists.
    """
    where = shorten(directory, 200)
    reason = err.strerror or str(err)
    if not os.path.isdir(directory):
        why = f"the folder {where} does not exist"
    elif err.errno == errno.ENOENT:  # the folder is there, yet takes no new file
        why = (
            f"the folder {where} takes no new files ({reason}: a special file system "
            "such as /proc or /sys?)"
        )
    elif err.errno in (errno.EACCES, errno.EPERM):
        why = f"no permission to create a file in the folder {where} ({reason})"
    elif err.errno == errno.EROFS:
        why = f"the folder {where} is on a read-only file system"
    else:
        why = f"cannot create a file in the folder {where} ({reason})"
    return type(err)(err.errno or 0, why)


def _keep_owner(fd: int, old: os.stat_result) -> None:
    """Give the new file the old one's owner and group, when that is allowed."""
    fchown = getattr(os, "fchown", None)
    new = os.fstat(fd)
    if fchown is None or (new.st_uid, new.st_gid) == (old.st_uid, old.st_gid):
        return
    try:
        fchown(fd, old.st_uid, old.st_gid)
    except OSError:  # not ours to give: keep the writer's
        pass


def _unlink(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _sync_directory(directory: str) -> None:
    """Make the rename durable; not every system can open a directory."""
    try:
        fd = os.open(directory or ".", os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class _Terminated(BaseException):
    """Raised by the temporary signal handler, so that clean-up code runs."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


#: Signals whose default action ends the process without Python's clean-up.
#: (SIGINT already raises KeyboardInterrupt.)
_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class _CleanupOnSignal:
    """While a temporary file exists, turn a terminating signal into an exception.

    Only in the main thread (Python delivers signals there) and only for
    signals left at their default action (a program's own handler, or an
    ignored signal, is not touched).  Once the temporary file is removed,
    the signal is raised again with its default action, so the process
    ends as it would have.
    """

    def __init__(self, tmp: str):
        self.tmp = tmp
        self.saved: list[tuple[int, Any]] = []

    def __enter__(self) -> _CleanupOnSignal:
        if threading.current_thread() is not threading.main_thread():
            return self
        for signum in _SIGNALS:
            try:
                if signal.getsignal(signum) is signal.SIG_DFL:
                    signal.signal(signum, self._handle)
                    self.saved.append((signum, signal.SIG_DFL))
            except (ValueError, OSError):  # pragma: no cover - not allowed here
                pass
        return self

    @staticmethod
    def _handle(signum: int, frame: object) -> None:
        raise _Terminated(signum)

    def __exit__(self, kind: object, error: BaseException | None, tb: object) -> None:
        for signum, handler in self.saved:
            signal.signal(signum, handler)
        if isinstance(error, _Terminated):
            _unlink(self.tmp)
            os.kill(os.getpid(), error.signum)  # the default action: the process ends
