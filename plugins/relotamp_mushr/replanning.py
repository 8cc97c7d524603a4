"""The executor's re-plan, in a child process that cannot starve the executor's event loop.

Planning is CPU-bound, and parts of it (the C++ optimiser, shapely, numpy) hold the
interpreter lock for long stretches.  In a thread of the executor process that stalls the
event loop: pose messages wait unread and the stale-pose check stops the car (safe, but
spurious).  A child process has its own interpreter lock, so the loop keeps reading poses
and feeding the mux zero-speed commands while the child plans.

The child is a fresh interpreter (`python -m relotamp_mushr.replanning`, not a fork: the
executor process has threads and open sockets, and not `multiprocessing`'s spawn, which
re-imports the caller's `__main__`).  It gets `(target, args, kwargs)` pickled on stdin
and answers on stdout; whatever the planner prints goes to its stderr.  It runs in its own
session (the terminal's Ctrl-C is the executor's to handle) at a lower priority, so on a
busy machine the executor's loop wins the CPU.  Leaving `ReplanProcess`'s `async with`
always ends the child: no path out of the executor leaves a planner running.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import pickle
import signal
import struct
import subprocess
import sys
import traceback
from collections.abc import Awaitable, Callable
from typing import Any

#: niceness added to the planning child (the executor's loop comes first)
CHILD_NICENESS = 5
#: wall seconds the child gets to end after SIGTERM before SIGKILL
TERMINATE_GRACE = 0.2
_STDERR_TAIL = 2000


class ReplanFailed(Exception):
    """The child found no plan (`kind` "expected": a `RelotampError`), raised anything
    else ("crash"; `detail` has the traceback), or died without an answer ("died")."""

    def __init__(self, message: str, kind: str, detail: str = ""):
        super().__init__(message)
        self.kind, self.detail = kind, detail


class ReplanProcess:
    """`async with ReplanProcess(target, *args, **kwargs) as job:` runs `target` (a
    module-level function: it is pickled by name) in a child interpreter;
    `await job.wait(tick, period)` is its return value, or raises `ReplanFailed`.

    Starting the child (fork and exec of a large process, which waits for the child to
    be scheduled) and talking to it happen in worker threads that sleep in system calls,
    so the event loop runs on meanwhile."""

    def __init__(self, target: Callable[..., Any], *args: Any, **kwargs: Any):
        self._job = pickle.dumps((target, args, kwargs))
        self._process: subprocess.Popen | None = None
        self._starting: asyncio.Future | None = None
        self._output: asyncio.Future | None = None

    async def __aenter__(self) -> ReplanProcess:
        self._starting = asyncio.ensure_future(asyncio.to_thread(self._start))
        self._process = await asyncio.shield(self._starting)
        path = pickle.dumps(list(sys.path))  # the child imports what this process can
        message = struct.pack("!QQ", len(path), len(self._job)) + path + self._job
        self._output = asyncio.ensure_future(asyncio.to_thread(self._process.communicate, message))
        return self

    @staticmethod
    def _start() -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "relotamp_mushr.replanning"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,  # its own process group: Ctrl-C is not sent to it, killpg ends it all
        )

    async def __aexit__(self, *exc: Any) -> None:
        await self.close()

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def done(self) -> bool:
        return self._output is not None and self._output.done()

    async def wait(self, tick: Callable[[], Awaitable[Any]], period: float) -> Any:
        """Await `tick()` every `period` wall seconds until the child ends; then its
        answer.  An exception from `tick` propagates (and `async with` ends the child)."""
        assert self._output is not None, "use `async with`"
        while not self._output.done():
            await tick()
            await asyncio.wait({self._output}, timeout=period)
        return self._answer()

    def _answer(self) -> Any:
        assert self._output is not None and self._process is not None
        try:
            stdout, stderr = self._output.result()
        except (OSError, ValueError) as exc:  # a broken pipe to a child that died at once
            stdout, stderr = b"", str(exc).encode()
        try:
            answer = pickle.loads(stdout) if stdout else None
        except Exception:  # noqa: BLE001 - a truncated answer is a dead child
            answer = None
        if isinstance(answer, tuple) and answer and answer[0] == "ok":
            return answer[1]
        if isinstance(answer, tuple) and len(answer) == 4 and answer[0] == "error":
            raise ReplanFailed(answer[2], answer[1], answer[3])
        tail = stderr.decode("utf-8", "replace")[-_STDERR_TAIL:].strip()
        raise ReplanFailed(
            f"the planning process ended without an answer (exit code {self._process.returncode})", "died", tail
        )

    async def close(self) -> None:
        """End the child and anything it started (SIGTERM to its process group, SIGKILL
        after `TERMINATE_GRACE`); never raises."""
        if self._process is None and self._starting is not None:  # cancelled while starting
            with contextlib.suppress(BaseException):
                self._process = await self._starting
        proc = self._process
        if proc is not None and proc.poll() is None:
            for sig in (signal.SIGTERM, signal.SIGKILL):
                with contextlib.suppress(ProcessLookupError, PermissionError, OSError):
                    os.killpg(proc.pid, sig)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    await asyncio.to_thread(proc.wait, TERMINATE_GRACE)
                    break
        if self._output is not None:
            with contextlib.suppress(BaseException):
                await asyncio.wait_for(asyncio.shield(self._output), TERMINATE_GRACE)


def _child_main() -> None:
    """The child: read the job from stdin, run it, pickle the answer to stdout."""
    answer_to = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # the planner's prints go to stderr, never into the answer
    with contextlib.suppress(OSError):
        os.nice(CHILD_NICENESS)
    data = sys.stdin.buffer.read()
    n_path, n_job = struct.unpack("!QQ", data[:16])
    sys.path[:] = pickle.loads(data[16 : 16 + n_path])
    try:
        target, args, kwargs = pickle.loads(data[16 + n_path : 16 + n_path + n_job])
        answer: tuple[Any, ...] = ("ok", target(*args, **kwargs))
    except BaseException as exc:  # every failure goes back to the executor, which stops the car
        from relotamp.errors import RelotampError

        if isinstance(exc, RelotampError):
            answer = ("error", "expected", str(exc), "")
        else:
            answer = ("error", "crash", f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=8))
    try:
        out = pickle.dumps(answer)
    except Exception as exc:  # noqa: BLE001 - an answer that cannot travel is a crash
        out = pickle.dumps(("error", "crash", f"the re-plan's answer cannot be pickled: {exc}", ""))
    answer_to.write(out)
    answer_to.close()


if __name__ == "__main__":
    _child_main()
