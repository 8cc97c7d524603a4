"""Building the Drake MultibodyPlant of a task: floor and walls, free blocks, the car.

Frames: W world (the room's corner at the origin, z up).  The floor and the four walls are
geometry on one body `room` welded to the world, never on the world body itself: locking
a free body's joint segfaults when collision geometry sits on the world body (drake issue
24773), and far blocks are locked for speed (`run.py`).

Each block is a free body whose frame is at its reference point on the floor (z = 0).  It
carries two collision geometries so that its floor friction and its bumper friction can
differ (Drake combines the two geometries' coefficients of a contact pair as
2 mu_a mu_b / (mu_a + mu_b), one number per geometry):

* `side`: the whole prism, seen by the car, the walls and the other blocks, with a
  coefficient chosen so that the pair (side, bumper) combines to `ObjectSpec.friction`;
* `base`: a thin slab of the same footprint, seen by the floor only, with a coefficient
  chosen so that (base, floor) combines to `PhysicsParams.floor_friction`.

The car is one body (chassis and flat bumper) on a planar joint (x, y, theta) from the
world; `car.py` imposes its velocities each control period, so its large mass only keeps
contact impulses from disturbing the commanded motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from relotamp.task.model import Task

CONTACT_MODELS = ("hydroelastic_with_fallback", "hydroelastic", "point")
APPROXIMATIONS = ("lagged", "similar", "sap", "tamsi")

ROOM = "room"  # the body that carries the floor and the walls, welded to the world
FLOOR = "floor"  # contact owner names of the room's geometries
WALL = "wall"
CAR = "car"


@dataclass(frozen=True)
class PhysicsParams:
    """The physical model's numbers (docs/simulation.md explains each default).

    floor_friction: block-floor Coulomb coefficient.  0.35 is a wooden or plastic block on a
      sealed indoor floor (0.3-0.4); it only has to exceed a/g = 0.07 for a block to stop
      with the car when it brakes at 0.73 m/s^2, and the quasi-static slip limit of a flat
      pusher does not depend on it.
    block_height: the blocks are cubes in the paper (0.15 m).
    hydroelastic_modulus: of the blocks (Pa); rigid floor, walls and car.
    """

    time_step: float = 0.004
    contact_model: str = "hydroelastic_with_fallback"
    contact_approximation: str = "lagged"
    floor_friction: float = 0.35
    block_height: float = 0.15
    hydroelastic_modulus: float = 1.0e6
    dissipation: float = 20.0  # Hunt-Crossley (s/m)
    near_rigid_threshold: float = 1.0  # SAP's beta
    car_mass: float = 500.0
    car_height: float = 0.12
    car_clearance: float = 0.01  # gap between the car's geometry and the floor (m)
    bumper_thickness: float = 0.01

    def __post_init__(self) -> None:
        for name in (
            "time_step",
            "block_height",
            "hydroelastic_modulus",
            "car_mass",
            "car_height",
            "bumper_thickness",
        ):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v}")
        for name in ("floor_friction", "dissipation", "car_clearance", "near_rigid_threshold"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {v}")
        if self.contact_model not in CONTACT_MODELS:
            raise ValueError(f"contact_model must be one of {', '.join(CONTACT_MODELS)}, got {self.contact_model!r}")
        if self.contact_approximation not in APPROXIMATIONS:
            raise ValueError(
                f"contact_approximation must be one of {', '.join(APPROXIMATIONS)}, got {self.contact_approximation!r}"
            )
        if self.time_step > 0.02:
            raise ValueError(f"time_step {self.time_step} s is too coarse for contact (at most 0.02 s)")


def partner_friction(mu_pair: float, mu_partner: float) -> float:
    """The coefficient a geometry needs so that, against one of `mu_partner`, Drake's
    combination 2ab/(a+b) gives `mu_pair` (requires mu_pair < 2 mu_partner)."""
    if mu_pair <= 0:
        return 0.0
    return mu_pair * mu_partner / (2.0 * mu_partner - mu_pair)


@dataclass
class SimModel:
    """The built diagram and what the run loop needs to find in it."""

    diagram: Any
    plant: Any
    scene_graph: Any
    car_body: Any
    car_joint: Any
    blocks: dict[str, Any]  # object name -> free body
    owner: dict[Any, str] = field(default_factory=dict)  # GeometryId -> floor | wall | car | object
    base_geometry: dict[str, Any] = field(default_factory=dict)  # object -> its base slab's GeometryId
    floor_geometry: Any = None
    symmetry_period: dict[str, float] = field(default_factory=dict)  # object -> rad
    meshcat: Any = None
    visualizer: Any = None


def _obj_text(xy: np.ndarray, z0: float, z1: float) -> str:
    """An OBJ of the convex prism over the polygon `xy` (K, 2) (for a Drake `Convex`)."""
    lines = [f"v {x:.9g} {y:.9g} {z0:.9g}" for x, y in xy] + [f"v {x:.9g} {y:.9g} {z1:.9g}" for x, y in xy]
    K = len(xy)
    faces = [list(range(K, 0, -1)), list(range(K + 1, 2 * K + 1))]
    for k in range(K):
        n = (k + 1) % K
        faces.append([k + 1, n + 1, K + n + 1, K + k + 1])
    lines += ["f " + " ".join(str(i) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def _prism_shape(spec, z0: float, z1: float):
    """A Drake shape of the object's footprint extruded z0..z1, and the pose of its frame in
    the body frame: a Box for a square (centred on the reference point), else a Convex."""
    from pydrake.geometry import Box, Convex, InMemoryMesh
    from pydrake.math import RigidTransform

    poly = spec.shape.polygon()
    if spec.shape.square is not None:
        centre = np.mean(poly.vertices, axis=0)
        side = float(spec.shape.square)
        return Box(side, side, z1 - z0), RigidTransform([centre[0], centre[1], 0.5 * (z0 + z1)])
    from pydrake.common import MemoryFile

    mesh = InMemoryMesh(mesh_file=MemoryFile(_obj_text(np.asarray(poly.vertices), z0, z1), ".obj", spec.name))
    return Convex(mesh), RigidTransform()


class _Builder:
    """The plant being built: contact properties, the owner of every collision geometry."""

    def __init__(self, task: Task, params: PhysicsParams):
        from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
        from pydrake.systems.framework import DiagramBuilder

        self.task, self.params = task, params
        self.builder = DiagramBuilder()
        config = MultibodyPlantConfig(
            time_step=params.time_step,
            contact_model=params.contact_model,
            discrete_contact_approximation=params.contact_approximation,
            sap_near_rigid_threshold=params.near_rigid_threshold,
        )
        self.plant, self.scene_graph = AddMultibodyPlant(config, self.builder)
        self.owner: dict[Any, str] = {}
        # One reference coefficient for the car's and the walls' geometry, the floor's own;
        # the blocks' coefficients are solved for so that each pair combines to the task's.
        self.mu_car = max([1.0, *(float(o.friction) for o in task.objects)])
        self.mu_floor = max(1.0, float(params.floor_friction))

    def props(self, friction: float, compliant: bool, size: float = 0.05) -> Any:
        """Proximity properties: Coulomb friction, dissipation, hydroelastic rigid or compliant."""
        from pydrake.geometry import (
            AddCompliantHydroelasticProperties,
            AddContactMaterial,
            AddRigidHydroelasticProperties,
            ProximityProperties,
        )
        from pydrake.multibody.plant import CoulombFriction

        p = ProximityProperties()
        AddContactMaterial(
            dissipation=self.params.dissipation, friction=CoulombFriction(friction, friction), properties=p
        )
        if self.params.contact_model != "point":
            if compliant:
                AddCompliantHydroelasticProperties(
                    resolution_hint=size, hydroelastic_modulus=self.params.hydroelastic_modulus, properties=p
                )
            else:
                AddRigidHydroelasticProperties(resolution_hint=size, properties=p)
        return p

    def collide(self, body: Any, X: Any, shape: Any, name: str, props: Any, owner: str, rgba: list[float]) -> Any:
        gid = self.plant.RegisterCollisionGeometry(body, X, shape, name, props)
        self.plant.RegisterVisualGeometry(body, X, shape, name + "_visual", np.array(rgba))
        self.owner[gid] = owner
        return gid

    def add_room(self) -> Any:
        """Floor, walls and the room's fixed pieces on one body welded to the world
        (drake#24773); the floor's id."""
        from pydrake.geometry import Box
        from pydrake.math import RigidTransform
        from pydrake.multibody.tree import SpatialInertia, UnitInertia

        plant = self.plant
        x0, y0, x1, y1 = self.task.workspace.bounds
        W, H, cx, cy = x1 - x0, y1 - y0, 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        room = plant.AddRigidBody(ROOM, SpatialInertia(1.0, np.zeros(3), UnitInertia(1.0, 1.0, 1.0)))
        plant.WeldFrames(plant.world_frame(), room.body_frame(), RigidTransform())
        margin, thick, wall_h = 0.3, 0.2, 0.3
        floor = Box(W + 2 * margin, H + 2 * margin, 0.1)
        floor_id = self.collide(
            room,
            RigidTransform([cx, cy, -0.05]),
            floor,
            "floor",
            self.props(self.mu_floor, False),
            FLOOR,
            [0.92, 0.92, 0.9, 1.0],
        )
        walls = {
            "wall_south": (Box(W + 2 * thick, thick, wall_h), [cx, y0 - thick / 2, wall_h / 2]),
            "wall_north": (Box(W + 2 * thick, thick, wall_h), [cx, y1 + thick / 2, wall_h / 2]),
            "wall_west": (Box(thick, H, wall_h), [x0 - thick / 2, cy, wall_h / 2]),
            "wall_east": (Box(thick, H, wall_h), [x1 + thick / 2, cy, wall_h / 2]),
        }
        for name, (shape, p) in walls.items():
            self.collide(
                room, RigidTransform(p), shape, name, self.props(self.mu_car, False), WALL, [0.45, 0.45, 0.5, 1.0]
            )
        self.add_fixed(room, wall_h)
        return floor_id

    def add_fixed(self, room: Any, height: float) -> None:
        """The room's fixed pieces (`relotamp.task.room.room_of`) as convex prisms welded
        with the walls: obstacles (owner "obstacle NAME", brown), map areas and the walls of
        a non-rectangular boundary (owner `WALL`)."""
        from pydrake.common import MemoryFile
        from pydrake.geometry import Convex, InMemoryMesh
        from pydrake.math import RigidTransform

        from relotamp.task.room import room_of

        for i, piece in enumerate(room_of(self.task).pieces):
            name = f"fixed_{i}_{piece.name}"
            mesh = InMemoryMesh(mesh_file=MemoryFile(_obj_text(piece.vertices, 0.0, height), ".obj", name))
            obstacle = piece.kind == "obstacle"
            owner = f"obstacle {piece.name}" if obstacle else WALL
            rgba = [0.61, 0.48, 0.36, 1.0] if obstacle else [0.45, 0.45, 0.5, 1.0]
            props = self.props(self.mu_car, False)
            self.collide(room, RigidTransform(), Convex(mesh), name, props, owner, rgba)

    def add_block(self, spec: Any) -> tuple[Any, Any, Any]:
        """A free prism with the object's mass; (body, side geometry id, base geometry id)."""
        from pydrake.multibody.tree import CalcSpatialInertia

        h = self.params.block_height
        side_shape, X_side = _prism_shape(spec, 0.0, h)
        base_shape, X_base = _prism_shape(spec, 0.0, min(0.02, 0.25 * h))
        volume = CalcSpatialInertia(side_shape, 1.0).get_mass()  # unit density, about the shape frame
        M = CalcSpatialInertia(side_shape, float(spec.mass) / volume)
        body = self.plant.AddRigidBody(spec.name, M.ReExpress(X_side.rotation()).Shift(-X_side.translation()))
        size = float(np.sqrt(spec.shape.polygon().area)) / 2
        mu_side = partner_friction(float(spec.friction), self.mu_car)
        mu_base = partner_friction(float(self.params.floor_friction), self.mu_floor)
        sid = self.plant.RegisterCollisionGeometry(body, X_side, side_shape, "side", self.props(mu_side, True, size))
        bid = self.plant.RegisterCollisionGeometry(body, X_base, base_shape, "base", self.props(mu_base, True, size))
        self.plant.RegisterVisualGeometry(body, X_side, side_shape, "visual", np.array([0.95, 0.78, 0.2, 1.0]))
        self.owner[sid] = self.owner[bid] = spec.name
        return body, sid, bid

    def add_car(self) -> tuple[Any, Any]:
        """Chassis and bumper as one body on a planar joint from the world; (body, joint)."""
        from pydrake.geometry import Box
        from pydrake.math import RigidTransform
        from pydrake.multibody.tree import PlanarJoint, SpatialInertia

        r, p = self.task.robot, self.params
        t, zc = p.bumper_thickness, p.car_clearance + p.car_height / 2
        car = self.plant.AddRigidBody(
            CAR, SpatialInertia.SolidBoxWithMass(p.car_mass, r.rear + r.front, r.width, p.car_height)
        )
        chassis = Box(r.rear + r.front - t, r.width, p.car_height)
        X_chassis = RigidTransform([(r.front - t - r.rear) / 2, 0.0, zc])
        props = self.props(self.mu_car, False)
        self.collide(car, X_chassis, chassis, "chassis", props, CAR, [0.2, 0.4, 0.85, 1.0])
        bumper = Box(t, r.width, p.car_height)
        self.collide(
            car, RigidTransform([r.front - t / 2, 0.0, zc]), bumper, "bumper", props, CAR, [0.1, 0.1, 0.1, 1.0]
        )
        joint = self.plant.AddJoint(
            PlanarJoint("car_planar", self.plant.world_frame(), car.body_frame(), damping=np.zeros(3))
        )
        return car, joint


def build_model(task: Task, params: PhysicsParams, *, meshcat: Any = None) -> SimModel:
    """The diagram (plant + scene graph, and a Meshcat visualiser when `meshcat` is given)
    with every block at its start pose and the car at the task's robot start."""
    from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
    from pydrake.math import RigidTransform, RollPitchYaw

    b = _Builder(task, params)
    floor_id = b.add_room()
    blocks, side_ids, base_ids = {}, [], []
    for spec in task.objects:
        blocks[spec.name], sid, bid = b.add_block(spec)
        side_ids.append(sid)
        base_ids.append(bid)
    car, joint = b.add_car()
    b.plant.Finalize()

    # The blocks' base slabs see only the floor; their sides never see it.
    others = [g for g in b.owner if g != floor_id and g not in base_ids]
    cfm = b.scene_graph.collision_filter_manager()
    cfm.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(base_ids), GeometrySet(others)))
    cfm.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(side_ids), GeometrySet([floor_id])))
    cfm.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(base_ids)))

    for spec in task.objects:
        x, y, th = spec.pose.as_tuple()
        b.plant.SetDefaultFloatingBaseBodyPose(blocks[spec.name], RigidTransform(RollPitchYaw(0, 0, th), [x, y, 0.0]))
    start = task.robot.start
    joint.set_default_pose([start.x, start.y], start.theta)

    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        visualizer = MeshcatVisualizer.AddToBuilder(b.builder, b.scene_graph, meshcat, MeshcatVisualizerParams())
    return SimModel(
        diagram=b.builder.Build(),
        plant=b.plant,
        scene_graph=b.scene_graph,
        car_body=car,
        car_joint=joint,
        blocks=blocks,
        owner=b.owner,
        base_geometry=dict(zip([o.name for o in task.objects], base_ids, strict=True)),
        floor_geometry=floor_id,
        symmetry_period={o.name: o.shape.polygon().symmetry_period for o in task.objects},
        meshcat=meshcat,
        visualizer=visualizer,
    )
