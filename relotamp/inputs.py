"""Reading an input file safely: only regular files, at most `max_file_bytes` (plans:
`max_plan_file_bytes`), strict UTF-8
(a byte-order mark is dropped), every failure an `InputError` naming the file."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from relotamp import limits
from relotamp.errors import InputError

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def _os_reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "file name too long"
    return exc.strerror or str(exc)


def check_input_file(path: Path, what: str = "file", size_limit: str = "max_file_bytes") -> os.stat_result:
    """stat() `path` and refuse anything but an existing regular file within the size limit
    (`size_limit`: the name of the limit in `relotamp.limits.Limits`)."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {_os_reason(exc)}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = next((label for test, label in _KINDS if test(st.st_mode)), "not a regular file")
        raise InputError(f"{path}: is {kind}; expected a {what} (only regular files are read)")
    most = getattr(limits.current(), size_limit)
    if st.st_size > most:
        raise InputError(f"{path}: " + limits.limit_error("the file size", f"{st.st_size} bytes", size_limit, most))
    return st


def read_text_input(path: str | Path, what: str = "file", size_limit: str = "max_file_bytes") -> str:
    """The text of an input file (see the module docstring)."""
    path = Path(path)
    check_input_file(path, what, size_limit)
    most = getattr(limits.current(), size_limit)
    try:
        with open(path, "rb") as fh:
            data = fh.read(most + 1)
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {_os_reason(exc)}") from None
    if len(data) > most:  # grew since stat()
        raise InputError(f"{path}: " + limits.limit_error("the file size", "larger", size_limit, most))
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(
            f"{path}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            f"expected a {what} saved as UTF-8"
        ) from None


def path_exists(path: Path) -> bool:
    """`path.exists()` that is False, not an OSError, for a name the OS cannot even look up."""
    try:
        return path.exists()
    except OSError:
        return False
