"""Registers the built-in benchmark runners."""

from relotamp.hookspecs import hookimpl


def _local(**options):
    from relotamp_runners.local import LocalRunner

    return LocalRunner(**options)


def _ray(**options):
    from relotamp_runners.ray_runner import RayRunner

    return RayRunner(**options)


@hookimpl
def relotamp_register_bench_runners(registry):
    registry.add(
        "local", _local, description="a pool of fresh worker processes on this machine, killed hard at budget + grace"
    )
    registry.add("ray", _ray, description="worker processes as Ray tasks on a Ray cluster (needs the 'ray' extra)")
