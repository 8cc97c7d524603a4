"""One benchmark run in a fresh, hard-killable process (shared by the local and Ray runners).

The worker (`python -m relotamp.bench.worker`) runs in its own session, so SIGKILL to its
process group ends it and anything it started, native solver code included.  The exit is
detected with `waitid(WNOWAIT)` before reaping, so the group is killed while its id is
still ours, and the CPU time comes from `wait4`'s rusage.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from relotamp.bench.worker import STARTED_SUFFIX, base_record, n_objects_of, now_iso
from relotamp.interfaces.bench_runner import RunSpec

#: how much of the worker's stderr a crash record keeps
STDERR_TAIL = 2000
DEFAULT_GRACE = 15.0


def _stderr_tail(path: Path) -> str:
    try:
        with path.open("rb") as fh:
            fh.seek(0, os.SEEK_END)
            fh.seek(max(0, fh.tell() - STDERR_TAIL))
            return fh.read().decode("utf-8", errors="replace").strip()
    except OSError:
        return ""


def _describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with code {code}"


@dataclass
class WorkerProcess:
    """A running worker: launch with `start`, then `poll` until it gives a record."""

    spec: RunSpec
    grace: float
    runner: str
    env: dict[str, str] | None = None
    proc: subprocess.Popen | None = field(default=None, repr=False)

    def start(self) -> WorkerProcess:
        self._dir = Path(tempfile.mkdtemp(prefix="relotamp-run-"))
        self.result = self._dir / "result.json"
        self._stderr_path = self._dir / "stderr.txt"
        self.started_iso = now_iso()
        self.t0 = time.monotonic()
        self.deadline = self.t0 + self.spec.budget + self.grace
        with self._stderr_path.open("wb") as stderr:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "relotamp.bench.worker", str(self.result), "--grace", repr(self.grace)],
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=stderr,
                start_new_session=True,
                env=self.env,
            )
        try:
            self.proc.stdin.write(json.dumps(self.spec.to_dict()).encode())
            self.proc.stdin.close()
        except OSError:  # the worker died at once; `poll` reports it
            pass
        return self

    def _exited(self) -> bool:
        """Has the worker ended (without reaping it, so its group id stays ours)?"""
        try:
            info = os.waitid(os.P_PID, self.proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        except ChildProcessError:
            return True
        return info is not None

    def _kill_group(self) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)

    def _reap(self) -> tuple[int, float | None]:
        """(exit code as Popen reports it, CPU seconds of the worker) after it ended."""
        try:
            _, status, usage = os.wait4(self.proc.pid, 0)
        except ChildProcessError:
            return (self.proc.returncode if self.proc.returncode is not None else -9), None
        self.proc.returncode = os.waitstatus_to_exitcode(status)
        return self.proc.returncode, usage.ru_utime + usage.ru_stime

    def poll(self) -> dict[str, Any] | None:
        """The record once the worker ended or was killed at budget + grace; else None."""
        if self._exited():
            self._kill_group()  # anything the worker left behind
            code, cpu = self._reap()
            return self._finish(code, cpu, killed=False)
        if time.monotonic() >= self.deadline:
            return self.kill(timed_out=True)
        return None

    def kill(self, timed_out: bool = False) -> dict[str, Any]:
        """SIGKILL the worker's process group; the record says timeout (or crash)."""
        self._kill_group()
        code, cpu = self._reap()
        return self._finish(code, cpu, killed=timed_out)

    def _finish(self, code: int, cpu: float | None, killed: bool) -> dict[str, Any]:
        wall = time.monotonic() - self.t0
        record = None
        if not killed and self.result.exists():
            try:
                record = json.loads(self.result.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError, UnicodeDecodeError):
                record = None
        if record is None:
            record = self._failure_record(code, cpu, killed)
        elif code != 0:
            record["exit_code"] = code  # a record was written, then the process failed
        record.update(runner=self.runner, wall_time=wall, started=self.started_iso, finished=now_iso())
        self.cleanup()
        return record

    def _failure_record(self, code: int, cpu: float | None, killed: bool) -> dict[str, Any]:
        record = base_record(self.spec, self.runner)
        started = self._started_info()
        record["n_objects"] = started.get("n_objects") or n_objects_of(self.spec.scenario)
        if killed:
            limit = self.spec.budget + self.grace
            record["status"] = "timeout"
            if "wall" in started:
                record["planning_time"] = time.time() - started["wall"]
                if cpu is not None:
                    record["cpu_time"] = max(0.0, cpu - started.get("cpu", 0.0))
                record["message"] = f"killed at budget + grace = {limit:g} s (the planner did not stop at its budget)"
            else:
                record["message"] = (
                    f"killed at budget + grace = {limit:g} s before planning started "
                    "(start-up and task loading took longer than the grace; raise --grace)"
                )
            return record
        reason = _describe_exit(code) if code != 0 else "exited without writing a record"
        tail = _stderr_tail(self._stderr_path)
        record["status"] = "crash"
        record["exit_code"] = code
        record["message"] = f"worker {reason}" + (f"; stderr: {tail[-600:]}" if tail else "")
        record["stderr_tail"] = tail or None
        return record

    def _started_info(self) -> dict[str, Any]:
        try:
            return json.loads(self.result.with_name(self.result.name + STARTED_SUFFIX).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError, UnicodeDecodeError):
            return {}

    def cleanup(self) -> None:
        import shutil

        shutil.rmtree(self._dir, ignore_errors=True)


def run_in_subprocess(spec: RunSpec, grace: float = DEFAULT_GRACE, runner: str = "local", poll: float = 0.05) -> dict:
    """Run one spec in a fresh process, blocking; killed hard at budget + grace."""
    worker = WorkerProcess(spec, grace, runner).start()
    try:
        while (record := worker.poll()) is None:
            time.sleep(poll)
        return record
    except BaseException:  # interrupted or cancelled: leave no worker behind
        worker.kill()
        raise
