"""Writing a benchmark directory: `ledger.jsonl` (one record per line) and `config.json`.

Why it is built this way: a benchmark runs for hours and gets killed.  Each record is
appended as one `write` of a complete line on an O_APPEND descriptor, with SIGINT/SIGTERM
blocked around it, and fsync'd, so a finished run is either wholly in the ledger or not at
all.  A line cut short by a crash of the machine is moved to `ledger.jsonl.partial` (the
bytes are kept, never dropped) before anything is appended.  An exclusive `flock` on
`DIR/.lock` stops two `relotamp bench` processes from writing one directory; the kernel
drops it when the process dies, so there are no stale locks.  `config.json` keeps every
invocation (append-only history), replaced atomically.
"""

from __future__ import annotations

import json
import os
import signal
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from relotamp.bench.ledger_read import LEDGER_NAME, record_key
from relotamp.errors import InputError

CONFIG_NAME = "config.json"
CONFIG_FORMAT = "relotamp-bench-config/1"
LOCK_NAME = ".lock"
PARTIAL_SUFFIX = ".partial"


class LedgerWarning(UserWarning):
    """The ledger needed repair (a truncated last line was moved aside)."""


@dataclass
class LedgerState:
    """What a ledger already holds: key -> budget of its record."""

    budgets: dict[str, float] = field(default_factory=dict)
    #: key -> the method preset's versioned id (`relopush-boss-v2`) the record was planned with
    method_ids: dict[str, str] = field(default_factory=dict)
    records: list[dict[str, Any]] = field(default_factory=list)
    repaired: bool = False

    def remember(self, record: dict[str, Any]) -> None:
        key = record_key(record)
        self.budgets[key] = float(record.get("budget", "nan"))
        if record.get("method_id"):
            self.method_ids[key] = str(record["method_id"])
        self.records.append(record)


@contextmanager
def _signals_blocked():
    """Hold SIGINT/SIGTERM until the write is complete (delivered right after)."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _is_record(line: bytes) -> bool:
    try:
        record = json.loads(line)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return False
    return isinstance(record, dict) and str(record.get("format", "")).startswith("relotamp-bench-record/")


class Ledger:
    """The benchmark directory of one `relotamp bench` process (hold it with `with`)."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        self.path = self.directory / LEDGER_NAME
        self._lock_fd: int | None = None
        self._fd: int | None = None

    # --- lifetime ---------------------------------------------------------------------

    def __enter__(self) -> Ledger:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> LedgerState:
        """Lock the directory, read (and repair) the ledger, open it for appending."""
        if self.directory.exists() and not self.directory.is_dir():
            raise InputError(f"{self.directory}: exists and is not a directory")
        self.directory.mkdir(parents=True, exist_ok=True)
        self._lock()
        try:
            self.state = self._load()
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        except BaseException:
            self.close()
            raise
        return self.state

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the flock
            self._lock_fd = None

    def _lock(self) -> None:
        import fcntl

        fd = os.open(self.directory / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise InputError(
                f"{self.directory} is being written by another `relotamp bench` (pid {holder}); "
                "wait for it, or give another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd = fd

    # --- reading ------------------------------------------------------------------------

    def _load(self) -> LedgerState:
        state = LedgerState()
        if not self.path.exists():
            return state
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1  # everything up to the last complete line
        if end < len(data):
            tail = data[end:]
            if _is_record(tail):  # complete but for its newline: keep it
                with self.path.open("ab") as fh:
                    fh.write(b"\n")
                data, end = data + b"\n", len(data) + 1
            elif tail.strip():
                self._move_aside(tail, end)
                state.repaired = True
            else:  # whitespace without a newline: harmless, cut it
                os.truncate(self.path, end)
        for lineno, line in enumerate(data[:end].split(b"\n"), start=1):
            if not line.strip():
                continue
            where = f"{self.path}:{lineno}"
            try:
                record = json.loads(line)
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                raise InputError(f"{where}: not a JSON record ({exc}); this is not a ledger relotamp wrote") from None
            if not isinstance(record, dict) or not str(record.get("format", "")).startswith("relotamp-bench-record/"):
                raise InputError(f"{where}: not a relotamp benchmark record; choose another --out")
            state.remember(record)
        return state

    def _move_aside(self, tail: bytes, end: int) -> None:
        """Keep the bytes of a half-written last line in `ledger.jsonl.partial`, then cut them."""
        partial = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        with partial.open("ab") as fh:
            fh.write(tail + b"\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.truncate(self.path, end)
        warnings.warn(
            f"{self.path}: the last line was cut short ({len(tail)} bytes, a run killed mid-write?); "
            f"moved it to {partial.name} and removed it from the ledger; that run will be redone",
            LedgerWarning,
            stacklevel=3,
        )

    # --- writing ------------------------------------------------------------------------

    def append(self, record: dict[str, Any]) -> None:
        """Append one record as one complete line, durably."""
        if self._fd is None:
            raise RuntimeError("the ledger is not open")
        line = (json.dumps(record, separators=(",", ":")) + "\n").encode("utf-8")
        with _signals_blocked():
            view = memoryview(line)
            while view:
                written = os.write(self._fd, view)
                view = view[written:]
            os.fsync(self._fd)
        self.state.remember(record)

    def add_invocation(self, parameters: dict[str, Any]) -> None:
        """Append this command's parameters to `config.json` (earlier invocations are kept)."""
        path = self.directory / CONFIG_NAME
        config: dict[str, Any] = {"format": CONFIG_FORMAT, "invocations": []}
        if path.exists():
            try:
                config = json.loads(path.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                raise InputError(f"{path}: not a relotamp bench config ({exc}); choose another --out") from None
            if not isinstance(config, dict) or config.get("format") != CONFIG_FORMAT:
                raise InputError(f"{path}: not a relotamp bench config; choose another --out")
        entry = {"time": datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z"), **parameters}
        config["invocations"] = [*config.get("invocations", []), entry]
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("w", encoding="utf-8") as fh:
            json.dump(config, fh, indent=2)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
