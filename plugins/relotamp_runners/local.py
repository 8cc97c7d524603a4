"""The `local` runner: N concurrent slots, one fresh worker process per run."""

from __future__ import annotations

import os
import time
from collections import deque
from collections.abc import Iterable, Iterator
from typing import Any

from relotamp.interfaces.bench_runner import BenchRunner, RunSpec
from relotamp_runners.process import DEFAULT_GRACE, WorkerProcess


def check_options(jobs: int | None, grace: float) -> int:
    """The number of slots; a clear error for nonsense options."""
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if grace < 0:
        raise ValueError(f"grace must be non-negative, got {grace}")
    return jobs


class LocalRunner(BenchRunner):
    """Runs each spec in its own `python -m relotamp.bench.worker` process, at most `jobs`
    at a time, each killed hard (SIGKILL to its process group) at budget + `grace` s."""

    name = "local"

    def __init__(self, jobs: int | None = None, grace: float = DEFAULT_GRACE, poll: float = 0.05, **_: Any):
        self.jobs = check_options(jobs, grace)
        self.grace = float(grace)
        self.poll = poll

    def run(self, specs: Iterable[RunSpec]) -> Iterator[dict[str, Any]]:
        pending = deque(specs)
        running: list[WorkerProcess] = []
        try:
            while pending or running:
                while pending and len(running) < self.jobs:
                    running.append(WorkerProcess(pending.popleft(), self.grace, self.name).start())
                finished = False
                for worker in list(running):
                    record = worker.poll()
                    if record is not None:
                        running.remove(worker)
                        finished = True
                        yield record
                if not finished:
                    time.sleep(self.poll)
        finally:  # Ctrl-C or an early close(): no worker outlives the benchmark
            for worker in running:
                worker.kill()
