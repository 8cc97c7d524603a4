"""Registers the Meshcat viewer (pydrake is imported only when a viewer is created)."""

from relotamp.hookspecs import hookimpl


def _create(**options):
    from relotamp_meshcat_viewer.viewer import MeshcatViewer

    return MeshcatViewer(**options)


@hookimpl
def relotamp_register_viewers(registry):
    registry.add(
        "meshcat",
        _create,
        description="pydrake Meshcat: room, objects, PT-graph, plan paths and animation; live or self-contained HTML",
    )
