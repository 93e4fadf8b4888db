"""A world's ramps and floor patches as DART collision shapes, on a body of their own.

A ramp is boxes whose top faces are its surfaces: one pitched box per incline and a level one for the
flat top, each thick enough that its lower edges stay hidden below the floor or inside the ramp. A
patch is a mat ``PATCH_THICKNESS`` thick lying on the floor with the patch's friction coefficient: a
wheel on a patch touches the mat only. (A patch flush with the floor would give a wheel contacts with
both shapes at once, and DART would apply both frictions.) DART gives a contact the smaller of the two
touching shapes' coefficients, so a patch's friction applies when it is below the wheels' own.
"""

from __future__ import annotations

import math

import dartpy as dart
import numpy as np
from scipy.spatial.transform import Rotation

from mplog.robot import Robot
from mplog.terrain import Patch, Ramp
from mplog.world import World

PATCH_THICKNESS = 0.002
"""Metres a patch's mat stands above the floor."""
_SLAB = 0.1
"""Metres of thickness of a ramp's boxes."""


def add_terrain(parent, world: World, friction: float):  # -> dart.dynamics.BodyNode | None
    """Weld a body holding ``world``'s ramps (surface ``friction``) and patches (their own) to ``parent``
    (a body of the fixed environment skeleton); None where the world has neither."""
    if not (world.ramps or world.patches):
        return None
    _, body = parent.getSkeleton().createWeldJointAndBodyNodePair(parent)
    body.setName("terrain")
    for ramp in world.ramps:
        for size, xyz, rotation in _ramp_boxes(ramp):
            _add_box(body, size, xyz, rotation, friction)
    for patch in world.patches:
        _add_patch(body, patch)
    return body


def _ramp_boxes(ramp: Ramp) -> list[tuple[list[float], np.ndarray, np.ndarray]]:
    """(size, centre, rotation matrix) in the world of each box of a ramp."""
    theta, h = ramp.slope, ramp.height
    incline = ramp.length / math.cos(theta)
    boxes = []
    for side in (-1.0, 1.0):  # the rising incline (side -1, below u = 0) and the falling one
        # Centre of the incline's surface, then the box's centre half a thickness below it, along its normal.
        u_mid = side * (0.5 * ramp.run - 0.5 * ramp.length)
        normal = np.array([side * math.sin(theta), 0.0, math.cos(theta)])
        centre = np.array([u_mid, 0.0, 0.5 * h]) - 0.5 * _SLAB * normal
        boxes.append(([incline, ramp.width, _SLAB], centre, Rotation.from_euler("y", side * theta).as_matrix()))
    if ramp.top > 0.0:
        boxes.append(([ramp.top, ramp.width, _SLAB], np.array([0.0, 0.0, h - 0.5 * _SLAB]), np.eye(3)))
    turn = Rotation.from_euler("z", ramp.yaw).as_matrix()
    offset = np.array([ramp.center[0], ramp.center[1], 0.0])
    return [(size, turn @ centre + offset, turn @ rotation) for size, centre, rotation in boxes]


def _add_patch(body, patch: Patch) -> None:
    xyz = np.array([patch.center[0], patch.center[1], 0.5 * PATCH_THICKNESS])
    rotation = Rotation.from_euler("z", patch.yaw).as_matrix()
    _add_box(body, [patch.size[0], patch.size[1], PATCH_THICKNESS], xyz, rotation, patch.friction)


def _add_box(body, size: list[float], xyz: np.ndarray, rotation: np.ndarray, friction: float) -> None:
    node = body.createShapeNode(dart.dynamics.BoxShape(size))
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, xyz
    node.setRelativeTransform(dart.math.Isometry3(pose))
    node.createCollisionAspect()
    node.createDynamicsAspect().setFrictionCoeff(friction)


def standing_pose(world: World | None, robot: Robot, start: tuple[float, float, float], lift: float) -> np.ndarray:
    """The 4 x 4 pose of base_link at planar pose ``start`` (x, y, yaw), ``lift`` metres above the plane
    fitted (least squares) through the ground under the four wheels, so a robot placed on a ramp stands on
    it; patches count with their mats. Without a world, the floor."""
    x, y, yaw = start
    c, s = math.cos(yaw), math.sin(yaw)
    local = 0.5 * np.array([(sx * robot.wheelbase, sy * robot.track_width) for sx in (1, -1) for sy in (1, -1)])
    xy = local @ np.array([[c, s], [-s, c]]) + np.array([x, y])
    if world is None:
        heights = np.zeros(len(local))
    else:
        heights = world.ground_height(xy) + PATCH_THICKNESS * ~np.isnan(world.friction_at(xy))
    (a, b, g), *_ = np.linalg.lstsq(np.c_[np.ones(len(local)), local], heights, rcond=None)
    up = np.array([-b, -g, 1.0]) / math.sqrt(1.0 + b * b + g * g)
    forward = np.array([1.0, 0.0, b]) / math.sqrt(1.0 + b * b)
    rotation = Rotation.from_euler("z", yaw).as_matrix() @ np.column_stack([forward, np.cross(up, forward), up])
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = np.array([x, y, a]) + lift * rotation[:, 2]
    return pose
