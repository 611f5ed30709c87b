"""Files a user names on the command line or in a scene: read them safely, write them atomically.

:func:`read_user_file` reads a scene file, a PNG or a lesson: only a *regular* file (a named
pipe would block the reader forever, a device could be endless), at most ``limit`` bytes.
:func:`write_atomic` writes through a temporary file in the same folder renamed over the target,
so a failed write leaves the old file whole; a new file gets the usual mode (0666 less the
umask), an existing file keeps its mode.  Errors name the path the user gave, never the
temporary file.

>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as folder:
...     write_atomic(os.path.join(folder, "note.txt"), b"hello")
...     read_user_file(os.path.join(folder, "note.txt"), limit=100, what="a note")
b'hello'
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from typing import BinaryIO

_READ_FLAGS = (os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
               | getattr(os, "O_BINARY", 0))
_TEMP_FLAGS = (os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
               | getattr(os, "O_BINARY", 0))
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"))


class UserFileError(ValueError):
    """A file that cannot be read: ``path`` as the user gave it, ``reason`` what is wrong."""

    def __init__(self, path: str, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


def read_user_file(path: str | os.PathLike[str], *, limit: int, what: str = "a file") -> bytes:
    """The bytes of the regular file at ``path``; :class:`UserFileError` if it is missing, not a
    regular file (``what`` names what was expected: "is a folder, not a scene file") or longer
    than ``limit`` bytes.  Nothing but a regular file is ever opened for reading data."""
    name = os.fspath(path)
    with open_regular(name, what) as f:
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise UserFileError(name, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise UserFileError(name, f"file is larger than {_size(limit)}; {what} is read up to that size")
    return data


def open_regular(path: str | os.PathLike[str], what: str = "a file") -> BinaryIO:
    """``path`` opened for reading in binary, after checking that it is a regular file.

    Checked twice: ``os.stat`` before opening (a pipe or device is never opened) and ``fstat``
    of what was opened (opened without blocking, so a pipe swapped in between cannot block).
    """
    name = os.fspath(path)
    try:
        _check_regular(name, os.stat(name).st_mode, what)
        fd = os.open(name, _READ_FLAGS)
    except UserFileError:
        raise
    except FileNotFoundError:
        raise UserFileError(name, "file not found") from None
    except IsADirectoryError:
        raise UserFileError(name, f"is a folder, not {what}") from None
    except OSError as exc:
        raise UserFileError(name, f"cannot read the file ({exc.strerror or exc})") from None
    try:
        _check_regular(name, os.fstat(fd).st_mode, what)     # O_NONBLOCK: no effect on a file
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def _check_regular(name: str, mode: int, what: str) -> None:
    if stat.S_ISREG(mode):
        return
    kind = next((k for test, k in _KINDS if test(mode)), "not a regular file")
    raise UserFileError(name, f"is {kind}, not {what} (only regular files are read)")


def write_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all (a temporary file renamed over it).

    A new file gets mode 0666 less the umask (as ``open`` gives it), an existing regular file
    keeps its mode.  Raises ``OSError`` whose ``filename`` is ``path`` as given, with a plain
    reason when ``path`` is a folder or its folder does not exist.
    """
    target = os.fspath(path)
    folder = os.path.dirname(target) or "."
    if os.path.isdir(target):
        raise IsADirectoryError(errno.EISDIR, "it is a folder; give the name of a file to write", target)
    if not os.path.isdir(folder):
        raise FileNotFoundError(errno.ENOENT, f"the folder {folder} does not exist", target)
    try:
        mode = _mode_to_keep(target)
        fd, tmp = _create_temp(folder, os.path.basename(target))
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            if mode is not None:
                os.chmod(tmp, mode)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    except OSError as exc:          # name the user's path, not the temporary file
        raise OSError(exc.errno, exc.strerror or str(exc), target) from None


def _mode_to_keep(target: str) -> int | None:
    """The permission bits of an existing regular file at ``target`` (None: a new file)."""
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return None
    return stat.S_IMODE(st.st_mode) & 0o777 if stat.S_ISREG(st.st_mode) else None


def _create_temp(folder: str, name: str) -> tuple[int, str]:
    """A new empty file ``.<name>.<random>.tmp`` in ``folder``, created with mode 0666 so the
    umask applies (``tempfile.mkstemp`` would make it 0600)."""
    for _ in range(100):
        tmp = os.path.join(folder, f".{name[:100]}.{os.urandom(4).hex()}.tmp")
        try:
            return os.open(tmp, _TEMP_FLAGS, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no free name for a temporary file", folder)


def _size(limit: int) -> str:
    """``1048576`` → ``"1 MiB"``; ``1000`` → ``"1000 bytes"``."""
    for unit, shift in (("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if limit >= 1 << shift and limit % (1 << shift) == 0:
            return f"{limit >> shift} {unit}"
    return f"{limit} bytes"
