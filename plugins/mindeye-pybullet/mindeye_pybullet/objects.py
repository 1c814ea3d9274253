"""The object catalogue: tabletop objects at real sizes, built from pybullet primitives.

Why primitives and not meshes: containers must be hollow for real contacts (a cup that
particles fall into, a bowl a banana lands in), and pybullet only gives concave collision
for static meshes. A ring of thin boxes is a hollow, dynamic cylinder.

Every spec is described in its *bottom frame* (origin at the centre of the object's
footprint, z up). The pybullet body frame sits at the centre of mass, `com_z` above the
bottom, so grasped objects hang and tilt as real ones do. Dimensions are metres.
Sizes are real, except that graspable bodies are kept below the Panda's 8 cm finger span
(a mug is 7.2 cm across instead of the usual 8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Part:
    kind: str  # "box" (dims = half extents), "cyl" (dims = radius, length), "sphere" (radius,)
    dims: tuple[float, ...]
    pos: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Grasp:
    """A grasp: the gripper's grasp point in the bottom frame, and the width the fingers
    close on. Top-down grasps close the fingers along the object's local y axis; side grasps
    approach horizontally from the robot's base and close them horizontally."""

    point: Vec3
    width: float
    side: bool = False  # approach horizontally from the robot (tall objects: a bottle)


@dataclass(frozen=True)
class Container:
    """The inside of a container, for the put-into and pour predicates."""

    inner_radius: float = 0.0  # round containers
    inner_half_xy: tuple[float, float] = (0.0, 0.0)  # boxes
    inner_height: float = 0.0

    def contains(self, local: Vec3) -> bool:
        x, y, z = local
        if z < -0.01 or z > self.inner_height + 0.01:
            return False
        if self.inner_radius > 0:
            return math.hypot(x, y) <= self.inner_radius
        return abs(x) <= self.inner_half_xy[0] and abs(y) <= self.inner_half_xy[1]


@dataclass(frozen=True)
class ObjectSpec:
    label: str
    parts: tuple[Part, ...]
    mass: float  # kg; 0 = static (fixed to the table)
    color: tuple[float, float, float, float]
    footprint: float  # radius kept free around it when laying out a scene
    height: float
    com_z: float
    grasp: Grasp | None = None
    container: Container | None = None
    spout: Vec3 | None = None  # where liquid leaves a pouring object (bottom frame)
    extra_parts: tuple[tuple[tuple[Part, ...], tuple[float, float, float, float]], ...] = ()
    switch: bool = False
    friction: float = 1.0
    min_reach: float = 0.0  # laid out at least this far from the robot base (m)
    max_reach: float = 9.0  # ... and at most this far (the tall plant: watering it from above)
    clearance: float | None = None  # what a held object must clear above it (default: height)
    aliases: tuple[str, ...] = field(default=())


def ring(outer_r: float, height: float, wall: float, n: int = 12, z0: float = 0.0,
         bottom: float = 0.005) -> tuple[Part, ...]:
    """A hollow cylinder: a bottom disc and n wall boxes around it."""
    half_chord = outer_r * math.tan(math.pi / n) + 0.001
    walls = tuple(
        Part("box", (wall / 2, half_chord, height / 2),
             ((outer_r - wall / 2) * math.cos(a), (outer_r - wall / 2) * math.sin(a),
              z0 + height / 2), (0.0, 0.0, a))
        for a in (2 * math.pi * i / n for i in range(n))
    )
    return (Part("cyl", (outer_r, bottom), (0.0, 0.0, z0 + bottom / 2)),) + walls


def open_box(half_x: float, half_y: float, height: float, wall: float) -> tuple[Part, ...]:
    return (
        Part("box", (half_x, half_y, wall / 2), (0, 0, wall / 2)),
        Part("box", (wall / 2, half_y, height / 2), (half_x - wall / 2, 0, height / 2)),
        Part("box", (wall / 2, half_y, height / 2), (-half_x + wall / 2, 0, height / 2)),
        Part("box", (half_x, wall / 2, height / 2), (0, half_y - wall / 2, height / 2)),
        Part("box", (half_x, wall / 2, height / 2), (0, -half_y + wall / 2, height / 2)),
    )


def _top_bar(top_z: float, length: float) -> tuple[Part, ...]:
    """A carrying bar over the body (a stove-top kettle's handle), along local x."""
    post_h = 0.045
    return (
        Part("box", (0.008, 0.008, post_h / 2), (length / 2 - 0.008, 0, top_z + post_h / 2)),
        Part("box", (0.008, 0.008, post_h / 2), (-length / 2 + 0.008, 0, top_z + post_h / 2)),
        Part("box", (length / 2, 0.012, 0.012), (0, 0, top_z + post_h + 0.012)),
    )


CATALOGUE: dict[str, ObjectSpec] = {}


def _add(spec: ObjectSpec) -> None:
    CATALOGUE[spec.label] = spec


_add(ObjectSpec(
    "cup", ring(0.033, 0.095, 0.004), 0.12, (0.85, 0.85, 0.95, 1), 0.05, 0.095, 0.035,
    grasp=Grasp((0, 0, 0.065), 0.066), container=Container(inner_radius=0.028, inner_height=0.095)))
_add(ObjectSpec(
    "mug", ring(0.036, 0.09, 0.005) + (
        Part("box", (0.005, 0.008, 0.03), (0.036 + 0.02, 0, 0.045)),
        Part("box", (0.012, 0.008, 0.004), (0.036 + 0.01, 0, 0.075)),
        Part("box", (0.012, 0.008, 0.004), (0.036 + 0.01, 0, 0.015))),
    0.25, (0.75, 0.15, 0.15, 1), 0.06, 0.09, 0.035,
    grasp=Grasp((0, 0, 0.06), 0.072), container=Container(inner_radius=0.03, inner_height=0.09)))
_add(ObjectSpec(
    "bowl", ring(0.1, 0.06, 0.005, n=18), 0.35, (0.95, 0.75, 0.3, 1), 0.11, 0.06, 0.015,
    container=Container(inner_radius=0.094, inner_height=0.06)))
_add(ObjectSpec(
    "bottle", (Part("cyl", (0.032, 0.2), (0, 0, 0.1)), Part("box", (0.012, 0.012, 0.02), (0, 0, 0.22))),
    0.22, (0.2, 0.6, 0.3, 1), 0.05, 0.24, 0.09, friction=1.5, min_reach=0.47,
    grasp=Grasp((0, 0, 0.222), 0.024), spout=(0.0, 0.0, 0.24)))
_add(ObjectSpec(
    "kettle", (Part("cyl", (0.07, 0.15), (0, 0, 0.075)),
               Part("box", (0.012, 0.05, 0.012), (0, 0.085, 0.11), (0.7, 0, 0)))
    + _top_bar(0.15, 0.1),
    0.35, (0.6, 0.6, 0.65, 1), 0.11, 0.21, 0.08,
    grasp=Grasp((0, 0, 0.207), 0.024), spout=(0.0, 0.122, 0.145)))
_add(ObjectSpec(
    "watering can", (Part("box", (0.06, 0.045, 0.07), (0, 0, 0.07)),
                     Part("box", (0.009, 0.08, 0.009), (0, 0.1, 0.11), (0.75, 0, 0)))
    + _top_bar(0.14, 0.1),
    0.3, (0.15, 0.45, 0.8, 1), 0.13, 0.2, 0.07,
    grasp=Grasp((0, 0, 0.197), 0.024), spout=(0.0, 0.155, 0.16)))
_add(ObjectSpec(
    "potted plant", (Part("cyl", (0.065, 0.11), (0, 0, 0.055)),), 1.5, (0.6, 0.35, 0.2, 1),
    0.1, 0.24, 0.05,
    extra_parts=(((Part("sphere", (0.075,), (0, 0, 0.17)),), (0.2, 0.65, 0.2, 1)),),
    container=Container(inner_radius=0.065, inner_height=0.25), max_reach=0.6,
    aliases=("plant",)))
_add(ObjectSpec(
    "light switch", (Part("box", (0.045, 0.06, 0.01), (0, 0, 0.01)),), 0.0,
    (0.9, 0.9, 0.88, 1), 0.08, 0.03, 0.0, switch=True, aliases=("switch",)))
_add(ObjectSpec(
    "banana", (Part("box", (0.075, 0.018, 0.018), (0, 0, 0.018)),), 0.12, (0.95, 0.85, 0.2, 1),
    0.085, 0.036, 0.018, grasp=Grasp((0, 0, 0.02), 0.036)))
_add(ObjectSpec(
    "apple", (Part("sphere", (0.036,), (0, 0, 0.036)),), 0.15, (0.8, 0.1, 0.1, 1), 0.05,
    0.072, 0.036, grasp=Grasp((0, 0, 0.036), 0.072)))
_add(ObjectSpec(
    "box", open_box(0.11, 0.08, 0.07, 0.005), 0.4, (0.7, 0.55, 0.35, 1), 0.14, 0.07, 0.02,
    container=Container(inner_half_xy=(0.1, 0.07), inner_height=0.07), aliases=("tray",)))

LABELS: tuple[str, ...] = tuple(CATALOGUE)
GRASPABLE = tuple(label for label, spec in CATALOGUE.items() if spec.grasp is not None)
CONTAINERS = ("bowl", "box")
POUR_SOURCES = ("kettle", "bottle")
POUR_TARGETS = ("cup", "mug", "bowl")


def build(p, spec: ObjectSpec, position: Vec3, yaw: float, client: int) -> int:
    """Create the body; `position` is where the bottom centre goes. Returns the body id."""
    col = _shape_array(p, spec.parts, spec.com_z, client, collision=True)
    vis = _shape_array(p, spec.parts, spec.com_z, client, collision=False)
    link_kw: dict = {}
    if spec.extra_parts or spec.switch:
        link_kw = _links(p, spec, client)
    orn = p.getQuaternionFromEuler((0, 0, yaw))
    body = p.createMultiBody(
        baseMass=spec.mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
        basePosition=(position[0], position[1], position[2] + spec.com_z),
        baseOrientation=orn, physicsClientId=client, **link_kw)
    p.changeVisualShape(body, -1, rgbaColor=spec.color, physicsClientId=client)
    for i, (_, color) in enumerate(spec.extra_parts):
        p.changeVisualShape(body, i, rgbaColor=color, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=spec.friction, rollingFriction=0.002,
                     spinningFriction=0.002, physicsClientId=client)
    if spec.switch:
        p.changeVisualShape(body, 0, rgbaColor=(0.3, 0.3, 0.3, 1), physicsClientId=client)
    return body


def _links(p, spec: ObjectSpec, client: int) -> dict:
    masses, cols, viss, poss, orns, inertial_pos, inertial_orn, parents, types, axes = \
        [], [], [], [], [], [], [], [], [], []
    if spec.switch:
        # The rocker: a prismatic link held up by a weak motor (its spring), see World.
        button = (Part("box", (0.02, 0.03, 0.008), (0, 0, 0)),)
        masses.append(0.02)
        cols.append(_shape_array(p, button, 0.0, client, collision=True))
        viss.append(_shape_array(p, button, 0.0, client, collision=False))
        poss.append((0, 0, 0.028 - spec.com_z))
        types.append(p.JOINT_PRISMATIC)
        axes.append((0, 0, 1))
    for parts, _ in spec.extra_parts:
        masses.append(0.05)
        cols.append(_shape_array(p, parts, spec.com_z, client, collision=True))
        viss.append(_shape_array(p, parts, spec.com_z, client, collision=False))
        poss.append((0, 0, 0))
        types.append(p.JOINT_FIXED)
        axes.append((0, 0, 1))
    n = len(masses)
    orns = [(0, 0, 0, 1)] * n
    inertial_pos = [(0, 0, 0)] * n
    inertial_orn = [(0, 0, 0, 1)] * n
    parents = [0] * n
    return dict(linkMasses=masses, linkCollisionShapeIndices=cols, linkVisualShapeIndices=viss,
                linkPositions=poss, linkOrientations=orns,
                linkInertialFramePositions=inertial_pos,
                linkInertialFrameOrientations=inertial_orn, linkParentIndices=parents,
                linkJointTypes=types, linkJointAxis=axes)


def _shape_array(p, parts: tuple[Part, ...], com_z: float, client: int, *, collision: bool) -> int:
    kinds = {"box": p.GEOM_BOX, "cyl": p.GEOM_CYLINDER, "sphere": p.GEOM_SPHERE}
    kw: dict = dict(shapeTypes=[], radii=[], halfExtents=[], lengths=[])
    positions, orientations = [], []
    for part in parts:
        kw["shapeTypes"].append(kinds[part.kind])
        kw["halfExtents"].append(part.dims if part.kind == "box" else (0, 0, 0))
        kw["radii"].append(part.dims[0] if part.kind != "box" else 0)
        kw["lengths"].append(part.dims[1] if part.kind == "cyl" else 0)
        positions.append((part.pos[0], part.pos[1], part.pos[2] - com_z))
        orientations.append(p.getQuaternionFromEuler(part.rpy))
    if collision:
        return p.createCollisionShapeArray(collisionFramePositions=positions,
                                           collisionFrameOrientations=orientations,
                                           physicsClientId=client, **kw)
    return p.createVisualShapeArray(visualFramePositions=positions,
                                    visualFrameOrientations=orientations,
                                    physicsClientId=client, **kw)
