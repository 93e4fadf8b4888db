"""Wheel-ground friction as a tyre force model, so the floor has no preferred direction.

DART's own contact friction is a pyramid whose faces follow the world axes: a skid steer turning on
the spot then turns faster square to the axes than at 45 degrees, a simulator artefact. Here DART keeps
the normal (non-penetration) part of every wheel-ground contact, with its friction set to zero, and this
module adds the tangential part: isotropic Coulomb friction on the contact patch,

    F = -mu * N * v_slip / sqrt(|v_slip|^2 + SLIP_REGULARIZATION^2),

where ``v_slip`` is the velocity of the wheel's material at the contact point, projected on the contact's
tangent plane (taken from the contact normal, so ramps work), ``N`` is the normal force DART's contact
constraint gave on the previous step, and ``mu`` comes from ``mu_at`` at the contact point. The force is
applied to the wheel body at the contact point, so the wheel feels the reaction torque and the motor's
torque limit decides whether it keeps its speed. The law has no state and draws nothing at random, so the
same inputs give the same motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from mplog.geometry import FloatArray

FrictionLookup = Callable[[FloatArray], FloatArray]
"""``mu_at(points_xy)``: the ground's friction coefficient (N,) at world points (N, 2)."""

SLIP_REGULARIZATION = 0.02
"""m/s: slip speed under which the Coulomb force fades linearly to zero (a stiff viscous law there, which keeps
the explicit force stable and smooth; a wheel slipping 2 cm/s already gets 71% of mu * N)."""
LOAD_TIME_CONSTANT = 0.01
"""s: how fast a tyre's load follows the normal force of DART's rigid contact (a tyre's vertical compliance)."""
_RADIAL_TOLERANCE = 0.2
"""A contact belongs to a wheel when its point lies within this fraction of the radius of the wheel's sphere
and its normal is radial; anything else (the chassis touching something) is left to DART."""


class TyreForces:
    """Computes and applies the tangential wheel-ground forces before each DART step.

    ``wheels`` are the wheel bodies, ``hubs`` their centres in the chassis frame (m), ``radii`` their
    sphere radii (m); ``skeleton`` is the robot (free joint first, then one revolute joint per wheel, axis
    +y of the chassis), ``world`` the DART world whose last collision result holds the contacts.
    """

    def __init__(
        self,
        world,
        skeleton,
        wheels: Sequence,
        hubs: Sequence[Sequence[float]],
        radii: Sequence[float],
        friction: float,
        mu_at: FrictionLookup | None = None,
        slip_regularization: float = SLIP_REGULARIZATION,
    ) -> None:
        self._collisions = world.getLastCollisionResult
        self._skeleton = skeleton
        self._wheels = list(wheels)
        self._hubs = [tuple(float(c) for c in h) for h in hubs]
        self._radii = [float(r) for r in radii]
        self._friction = float(friction)
        self._mu_at = mu_at
        self._eps2 = float(slip_regularization) ** 2
        self._time_step = world.getTimeStep()
        self._load_blend = self._time_step / (LOAD_TIME_CONSTANT + self._time_step)
        self._loads = [0.0, 0.0, 0.0, 0.0]
        self._joints = [wheel.getParentJoint() for wheel in self._wheels]
        # Spin inertia over radius squared: the mass the ground feels along the rolling direction when the
        # motor is at its torque limit and no longer holds the wheel's speed.
        self._spin_masses = [
            wheel.getInertia().getMoment()[1, 1] / (radius * radius) for wheel, radius in zip(self._wheels, self._radii, strict=True)
        ]

    def apply(self) -> None:
        """Set the wheels' external forces for the coming step from the contacts of the last one."""
        skeleton = self._skeleton
        skeleton.clearExternalForces()
        contacts = self._collisions().getContacts()
        if not contacts:
            return
        rx, ry, rz, ox, oy, oz = skeleton.getPositions()[:6].tolist()
        velocities = skeleton.getVelocities().tolist()
        wx, wy, wz, vx, vy, vz = velocities[:6]
        spins = velocities[6:]
        rot = _rotation(rx, ry, rz)
        ax, ay, az = rot[1], rot[4], rot[7]  # the wheel axis: the chassis' y axis in the world
        hubs = []
        for hx, hy, hz in self._hubs:
            hubs.append(
                (
                    ox + rot[0] * hx + rot[1] * hy + rot[2] * hz,
                    oy + rot[3] * hx + rot[4] * hy + rot[5] * hz,
                    oz + rot[6] * hx + rot[7] * hy + rot[8] * hz,
                )
            )
        found = []
        for contact in contacts:
            px, py, pz = contact.point.tolist()
            wheel = self._wheel_of(px, py, pz, hubs)
            if wheel < 0:
                continue
            nx, ny, nz = contact.normal.tolist()
            fx, fy, fz = contact.force.tolist()
            found.append((wheel, px, py, pz, nx, ny, nz, abs(fx * nx + fy * ny + fz * nz)))
        if not found:
            return
        loads = self._wheel_loads(found)
        if self._mu_at is None:
            mus = [self._friction] * len(found)
        else:
            mus = np.asarray(self._mu_at(np.array([[f[1], f[2]] for f in found])), dtype=float).tolist()
        eps2 = self._eps2
        inv_dt = 1.0 / self._time_step
        limits = [joint.getForceUpperLimit(0) / radius for joint, radius in zip(self._joints, self._radii, strict=True)]
        for (wheel, px, py, pz, nx, ny, nz, _), normal, mu in zip(found, loads, mus, strict=True):
            hx, hy, hz = hubs[wheel]
            spin = spins[wheel]
            dx, dy, dz = px - ox, py - oy, pz - oz  # contact point from the chassis origin
            ex, ey, ez = px - hx, py - hy, pz - hz  # contact point from the wheel's hub
            # Velocity of the wheel's material at the contact point: chassis motion plus the wheel's spin.
            cx = vx + wy * dz - wz * dy + spin * (ay * ez - az * ey)
            cy = vy + wz * dx - wx * dz + spin * (az * ex - ax * ez)
            cz = vz + wx * dy - wy * dx + spin * (ax * ey - ay * ex)
            along = cx * nx + cy * ny + cz * nz
            sx, sy, sz = cx - along * nx, cy - along * ny, cz - along * nz
            scale = -mu * normal / math.sqrt(sx * sx + sy * sy + sz * sz + eps2)
            fx, fy, fz = scale * sx, scale * sy, scale * sz
            # The rolling direction in the tangent plane, and the force and slip along it.
            lx, ly, lz = ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx
            norm = math.sqrt(lx * lx + ly * ly + lz * lz)
            if norm > 1e-9:
                lx, ly, lz = lx / norm, ly / norm, lz / norm
                push = fx * lx + fy * ly + fz * lz
                bound = limits[wheel] + self._spin_masses[wheel] * abs(sx * lx + sy * ly + sz * lz) * inv_dt
                if abs(push) > bound:
                    cut = push - math.copysign(bound, push)
                    fx, fy, fz = fx - cut * lx, fy - cut * ly, fz - cut * lz
            self._wheels[wheel].addExtForce(np.array([fx, fy, fz]), np.array([px, py, pz]), False, False)

    def _wheel_loads(self, found: list[tuple]) -> list[float]:
        """The normal force each contact's tyre carries: DART's, shared as equally stiff tyres share it, and
        smoothed over LOAD_TIME_CONSTANT.

        Four rigid contacts under a rigid chassis are statically indeterminate: DART's contact solver returns
        one of many load sets with the same total force and moments, jumping between the diagonal pairs.
        Tyres of equal stiffness take the set of least squares, which for four wheels at the corners of a
        rectangle is DART's set minus its diagonal (warp) part. Rigid contacts also move the load between
        the axles within one step of a traction change, which with friction computed from the last step's
        loads rocks the load front to back; a tyre's vertical compliance makes that take time, the smoothing.
        """
        raw = [0.0, 0.0, 0.0, 0.0]
        for f in found:
            raw[f[0]] += f[7]
        shared = list(raw)
        if all(raw):
            fl, fr, rl, rr = raw
            warp = 0.25 * (fl - fr - rl + rr)
            shared = [max(fl - warp, 0.0), max(fr + warp, 0.0), max(rl + warp, 0.0), max(rr - warp, 0.0)]
        loads, alpha = self._loads, self._load_blend
        for i in range(4):
            loads[i] += alpha * (shared[i] - loads[i])
        counts = [0, 0, 0, 0]
        for f in found:
            counts[f[0]] += 1
        return [loads[f[0]] * (f[7] / raw[f[0]] if raw[f[0]] > 0 else 1.0 / counts[f[0]]) for f in found]

    def reset(self) -> None:
        """Forget the smoothed loads (the robot was put somewhere else)."""
        self._loads = [0.0, 0.0, 0.0, 0.0]

    def _wheel_of(self, px: float, py: float, pz: float, hubs: list[tuple[float, float, float]]) -> int:
        """Index of the wheel whose sphere surface the point lies on, or -1."""
        for i, ((hx, hy, hz), radius) in enumerate(zip(hubs, self._radii, strict=True)):
            gap = math.sqrt((px - hx) ** 2 + (py - hy) ** 2 + (pz - hz) ** 2)
            if abs(gap - radius) < _RADIAL_TOLERANCE * radius:
                return i
        return -1


def _rotation(rx: float, ry: float, rz: float) -> list[float]:
    """Row-major 3 x 3 rotation matrix of a rotation vector (Rodrigues)."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        return [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    kx, ky, kz = rx / angle, ry / angle, rz / angle
    s, c = math.sin(angle), math.cos(angle)
    t = 1.0 - c
    return [
        c + kx * kx * t,
        kx * ky * t - kz * s,
        kx * kz * t + ky * s,
        ky * kx * t + kz * s,
        c + ky * ky * t,
        ky * kz * t - kx * s,
        kz * kx * t - ky * s,
        kz * ky * t + kx * s,
        c + kz * kz * t,
    ]
