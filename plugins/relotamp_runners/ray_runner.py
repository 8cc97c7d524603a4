"""The `ray` runner: each run is a Ray task that launches the same worker process as the
local runner (so native code is killed the same way, at budget + grace, on its node).

The driver keeps at most `jobs` tasks in flight, waits with `ray.wait` timeouts, and
force-cancels a task that is still there `BACKSTOP` s after its own kill should have
happened (a wedged node).  On Ctrl-C it cancels every task (the task's clean-up kills its
worker process group).  Ray is imported lazily: the extra `relotamp[ray]` provides it.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterable, Iterator
from typing import Any

from relotamp.bench.worker import base_record, now_iso
from relotamp.errors import InputError
from relotamp.interfaces.bench_runner import BenchRunner, RunSpec
from relotamp_runners.local import check_options
from relotamp_runners.process import DEFAULT_GRACE, run_in_subprocess

#: seconds past budget + grace after which the driver force-cancels a task
BACKSTOP = 30.0


def _import_ray():
    try:
        import ray
    except ImportError:
        raise InputError(
            "the 'ray' runner needs Ray: pip install 'relotamp[ray]' (or pip install ray) on every node"
        ) from None
    return ray


def _task(spec_dict: dict[str, Any], grace: float) -> dict[str, Any]:
    """The body of the Ray task: one fresh worker process, killed hard at budget + grace."""
    return run_in_subprocess(RunSpec.from_dict(spec_dict), grace=grace, runner="ray")


class RayRunner(BenchRunner):
    """Runs specs as Ray tasks on the cluster at `address`, or on a local cluster of `jobs` CPUs."""

    name = "ray"

    def __init__(self, jobs: int | None = None, grace: float = DEFAULT_GRACE, address: str | None = None, **_: Any):
        self.ray = _import_ray()
        self.grace = float(grace)
        self.address = address or None
        self.jobs = check_options(jobs, grace) if jobs is not None or address is None else None

    def _connect(self) -> bool:
        """Connect (or start a local cluster); True if this runner started Ray."""
        ray = self.ray
        if ray.is_initialized():
            return False
        if self.address:
            try:
                ray.init(address=self.address, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise InputError(f"cannot connect to the Ray cluster at {self.address}: {exc}") from None
        else:
            ray.init(num_cpus=self.jobs, log_to_driver=False, include_dashboard=False)
        return True

    def run(self, specs: Iterable[RunSpec]) -> Iterator[dict[str, Any]]:
        ray = self.ray
        started_ray = self._connect()
        slots = self.jobs or max(1, int(ray.cluster_resources().get("CPU", 1)))
        remote = ray.remote(num_cpus=1, max_retries=0)(_task)
        pending = list(specs)[::-1]
        in_flight: dict[Any, tuple[RunSpec, float]] = {}
        try:
            while pending or in_flight:
                while pending and len(in_flight) < slots:
                    spec = pending.pop()
                    in_flight[remote.remote(spec.to_dict(), self.grace)] = (spec, time.monotonic())
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
                for ref in ready:
                    spec, t0 = in_flight.pop(ref)
                    yield self._result(ref, spec, time.monotonic() - t0)
                now = time.monotonic()
                for ref, (spec, t0) in list(in_flight.items()):
                    if now - t0 > spec.budget + self.grace + BACKSTOP:
                        ray.cancel(ref, force=True)
                        del in_flight[ref]
                        yield self._lost(
                            spec,
                            f"the Ray task did not return by budget + grace + {BACKSTOP:g} s; force-cancelled",
                            now - t0,
                        )
        finally:
            # Ray itself may already be going down (Ctrl-C reaches its local processes too);
            # a worker whose Ray task dies is killed by the kernel (PR_SET_PDEATHSIG)
            with contextlib.suppress(Exception):
                for ref in in_flight:
                    ray.cancel(ref, force=False)  # KeyboardInterrupt in the task: it kills its worker
            if started_ray:
                with contextlib.suppress(Exception):
                    ray.shutdown()

    def _result(self, ref: Any, spec: RunSpec, wall: float) -> dict[str, Any]:
        try:
            return self.ray.get(ref)
        except Exception as exc:  # noqa: BLE001 - a lost node or a Ray error is this run's crash
            return self._lost(spec, f"the Ray task failed: {type(exc).__name__}: {exc}", wall)

    def _lost(self, spec: RunSpec, message: str, wall: float) -> dict[str, Any]:
        record = base_record(spec, self.name)
        record.update(status="crash", message=message, wall_time=wall, finished=now_iso())
        return record
