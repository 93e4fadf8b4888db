"""Wheel-ground friction as a tyre force model, so the floor has no preferred direction.

DART's own contact friction is a pyramid whose faces follow the world axes: a skid steer turning on
the spot then turns faster square to the axes than at 45 degrees, a simulator artefact. Here DART keeps
the normal (non-penetration) part of every wheel-ground contact, with its friction set to zero, and this
module adds the tangential part: isotropic Coulomb friction on the contact patch,

    F = -mu * N * v_slip / sqrt(|v_slip|^2 + SLIP_REGULARIZATION^2),

where ``v_slip`` is the velocity of the wheel's material at the contact point, projected on the contact's
tangent plane (taken from the contact normal, so ramps work), ``N`` the wheel's load from the normal forces
of DART's contacts, and ``mu`` comes from ``mu_at`` at the contact point. The force acts on the wheel at
the contact point, so the wheel feels the reaction torque and the motor's torque limit decides whether it
keeps its speed. Nothing is drawn at random, so the same inputs give the same motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from mplog.geometry import FloatArray

FrictionLookup = Callable[[FloatArray], FloatArray]
"""``mu_at(points_xy)``: a floor patch's friction coefficient (N,) at world points (N, 2), NaN where no patch
lies (``World.friction_at``); the lower of it and the tyres' ``friction`` applies."""

SLIP_REGULARIZATION = 0.02
"""m/s: the slip speed under which the Coulomb force fades to zero (a stiff viscous law there, which keeps the
explicit force smooth; a wheel slipping 2 cm/s already gets 71% of mu * N)."""
REGULARIZATION_PER_STEP = 8.0
"""m/s per second of time step: the regularization grows with steps longer than 2.5 ms, so that the viscous
law's stiffness times the step stays below what an explicit force keeps stable on the chassis."""
LOAD_TIME_CONSTANT = 0.01
"""s: how fast a tyre's load follows the normal forces of DART's rigid contacts (a tyre's vertical compliance)."""
CONTACT_REFRESH = 0.008
"""s between reads of the contacts (which wheel touches what, normal, load; at least every step): reading them
is the model's main cost, and they change slowly next to LOAD_TIME_CONSTANT; forces are computed every step."""
_ZERO = np.zeros(3)
_HOLD_MARGIN = 0.8
"""Below this fraction of its torque limit a wheel motor is taken to hold its commanded speed."""
_RADIAL_TOLERANCE = 0.2
"""A contact belongs to a wheel when its point's squared distance from the wheel's hub is within this fraction
of the radius squared of the radius squared; anything else (the chassis touching something) is left to DART."""


class TyreForces:
    """Computes the tangential wheel-ground forces before each DART step and sets them as joint forces.

    ``wheels`` are the wheel bodies (order fl fr rl rr), ``hubs`` their centres in the chassis frame (m),
    ``radii`` their sphere radii (m); ``skeleton`` is the robot (a free joint, then one revolute joint per
    wheel about the chassis' y axis); ``world`` the DART world whose last collision result holds the contacts.
    ``mu_at`` gives floor patches' friction at contact points; without it the ground has ``friction`` everywhere.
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
        self._axles_set = False
        self._hubs = [tuple(float(c) for c in h) for h in hubs]
        self._mu_at = mu_at
        time_step = world.getTimeStep()
        self._eps2 = max(float(slip_regularization), REGULARIZATION_PER_STEP * time_step) ** 2
        self._inv_dt = 1.0 / time_step
        self._refresh_steps = max(1, round(CONTACT_REFRESH / time_step))
        refresh = self._refresh_steps * time_step
        self._load_blend = refresh / (LOAD_TIME_CONSTANT + refresh)
        self._joints = [wheel.getParentJoint() for wheel in wheels]
        self._traction_limits = [0.0, 0.0, 0.0, 0.0]
        self.set_ground(radii, friction)
        self.reset()

    def set_ground(self, radii: Sequence[float], friction: float) -> None:
        """The wheels' sphere radii (m) and the ground's friction coefficient where ``mu_at`` says nothing:
        a fault (a deflating tyre, a wet floor) may change them during a run. Call after the wheels' inertia
        is set, since the spin masses follow from it."""
        self._radii = [float(r) for r in radii]
        self._friction = float(friction)
        # Spin inertia over radius squared: the mass the ground feels along the rolling direction once the
        # motor is at its torque limit and no longer holds the wheel's speed.
        self._spin_masses = [
            wheel.getInertia().getMoment()[1, 1] / (radius * radius)
            for wheel, radius in zip(self._wheels, self._radii, strict=True)
        ]

    def reset(self) -> None:
        """Forget the contacts and the smoothed loads (the robot was put somewhere else)."""
        self._loads = [0.0, 0.0, 0.0, 0.0]
        self._touching: list[tuple] = []
        """Per wheel contact, in the chassis frame: wheel; normal (out of the ground); contact point from the
        hub (x, z) and from the chassis origin; rolling direction (x, z); the Coulomb bound mu * N."""
        self._until_refresh = 0
        self._motors_hold = True

    def apply(self) -> None:
        """Set the robot's joint forces for the coming step: the tyre forces at the wheels' contacts."""
        if self._until_refresh == 0:
            self._read_contacts()
            self._until_refresh = self._refresh_steps
        self._until_refresh -= 1
        tau = [0.0] * 10
        if self._touching:
            self._add_tyre_forces(tau)
        axles_set = bool(self._touching) and not self._motors_hold
        if self._axles_set and not axles_set:
            for body in self._wheels:
                body.setExtTorque(_ZERO, True)
        self._axles_set = axles_set
        self._skeleton.setForces(tau)

    def _read_contacts(self) -> None:
        """Which wheels touch the ground, with what normal and load, from DART's last collision result."""
        # Newtons at the tyre that the wheel motors' torque limits hold (read here: a fault may change them).
        self._traction_limits = [
            joint.getForceUpperLimit(0) / radius for joint, radius in zip(self._joints, self._radii, strict=True)
        ]
        rx, ry, rz, ox, oy, oz = self._skeleton.getPositions()[:6].tolist()
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = _rotation(rx, ry, rz)
        found = []
        raw = [0.0, 0.0, 0.0, 0.0]
        for contact in self._collisions().getContacts():
            # DART's wheel contacts are frictionless, so the contact force is the normal force.
            fx, fy, fz = contact.force.tolist()
            normal = math.sqrt(fx * fx + fy * fy + fz * fz)
            if normal < 1e-9:
                continue
            px, py, pz = contact.point.tolist()
            dx, dy, dz = px - ox, py - oy, pz - oz
            # The wheel on whose quarter of the chassis the point lies (order fl fr rl rr), if on its tyre.
            wheel = (0 if r0 * dx + r3 * dy + r6 * dz > 0 else 2) + (0 if r1 * dx + r4 * dy + r7 * dz > 0 else 1)
            hx, hy, hz = self._hubs[wheel]
            ex = dx - r0 * hx - r1 * hy - r2 * hz  # the contact point from the wheel's hub
            ey = dy - r3 * hx - r4 * hy - r5 * hz
            ez = dz - r6 * hx - r7 * hy - r8 * hz
            radius = self._radii[wheel]
            if abs(ex * ex + ey * ey + ez * ez - radius * radius) > _RADIAL_TOLERANCE * radius * radius:
                continue
            sign = 1.0 if fx * ex + fy * ey + fz * ez < 0 else -1.0  # the normal points from the ground to the hub
            raw[wheel] += normal
            found.append((wheel, normal, px, py, sign * fx / normal, sign * fy / normal, sign * fz / normal))
        shares = self._load_shares(raw)
        if self._mu_at is None:
            mus = [self._friction] * len(found)
        else:
            # A patch (NaN where there is none) applies where it is below the tyres' own friction, as DART would
            # combine two shapes' coefficients.
            patch = np.asarray(self._mu_at(np.array([f[2:4] for f in found])), dtype=float).reshape(-1)
            mus = np.fmin(patch, self._friction).tolist()
        touching = []
        for (wheel, normal, _, _, nx, ny, nz), mu in zip(found, mus, strict=True):
            # In the chassis frame: the normal, the contact point from the hub (a sphere touches one radius
            # from its hub against the normal) and from the chassis origin, and the rolling direction.
            bx, by, bz = r0 * nx + r3 * ny + r6 * nz, r1 * nx + r4 * ny + r7 * nz, r2 * nx + r5 * ny + r8 * nz
            radius = self._radii[wheel]
            ex, ey, ez = -radius * bx, -radius * by, -radius * bz
            hx, hy, hz = self._hubs[wheel]
            roll = math.hypot(bz, bx)
            lx, lz = (bz / roll, -bx / roll) if roll > 1e-9 else (1.0, 0.0)
            touching.append((wheel, bx, by, bz, ex, ez, hx + ex, hy + ey, hz + ez, lx, lz, mu * normal * shares[wheel]))
        self._touching = touching
        # While every tyre's friction torque stays well inside its motor's torque limit, the motors hold
        # the wheel speeds whatever the ground does, so the torque the ground puts on the axles cannot
        # change the motion (the SERVO constraint takes it all): it is then left out, which saves four
        # calls into DART a step. The margin covers the torque that spins the wheel itself up.
        self._motors_hold = all(t[-1] <= _HOLD_MARGIN * self._traction_limits[t[0]] for t in touching)

    def _load_shares(self, raw: list[float]) -> list[float]:
        """Per wheel, the factor that turns DART's normal forces (summed per wheel in ``raw``) into the load
        its tyre carries: shared as equally stiff tyres share it, and smoothed over LOAD_TIME_CONSTANT.

        Four rigid contacts under a rigid chassis are statically indeterminate: DART's contact solver returns
        one of many load sets with the same total force and moments, jumping between the diagonal pairs.
        Tyres of equal stiffness take the set of least squares, which for four wheels at the corners of a
        rectangle is DART's set minus its diagonal (warp) part. Rigid contacts also move the load between
        the axles within one step of a traction change, which with friction computed from earlier loads rocks
        the load front to back; a tyre's vertical compliance makes that take time, the smoothing.
        """
        fl, fr, rl, rr = raw
        if fl and fr and rl and rr:
            warp = 0.25 * (fl - fr - rl + rr)
            target: Sequence[float] = (
                max(fl - warp, 0.0),
                max(fr + warp, 0.0),
                max(rl + warp, 0.0),
                max(rr - warp, 0.0),
            )
        else:
            target = raw  # three wheels or fewer on the ground: the loads are determined
        loads, blend = self._loads, self._load_blend
        shares = []
        for i in range(4):
            loads[i] += blend * (target[i] - loads[i])
            shares.append(loads[i] / raw[i] if raw[i] > 0 else 0.0)
        return shares

    def _add_tyre_forces(self, tau: list[float]) -> None:
        """Put in ``tau`` (the generalized forces; the free joint's torque and force in the world come first)
        and on the wheel bodies the tyre force at every wheel contact, from the robot's present motion.

        Worked in the chassis frame, where the hubs, the wheel axis (y) and, between two reads of the
        contacts, the contact points stand still."""
        rx, ry, rz = self._skeleton.getPositions()[:3].tolist()
        wx, wy, wz, vx, vy, vz, *spins = self._skeleton.getVelocities().tolist()
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = _rotation(rx, ry, rz)
        # The chassis' angular and linear velocity in its own frame.
        ox, oy, oz = r0 * wx + r3 * wy + r6 * wz, r1 * wx + r4 * wy + r7 * wz, r2 * wx + r5 * wy + r8 * wz
        ux, uy, uz = r0 * vx + r3 * vy + r6 * vz, r1 * vx + r4 * vy + r7 * vz, r2 * vx + r5 * vy + r8 * vz
        eps2, inv_dt, sqrt, limits = self._eps2, self._inv_dt, math.sqrt, self._traction_limits
        mx = my = mz = gx = gy = gz = 0.0  # torque about and force at the chassis origin, chassis frame
        axles = [0.0, 0.0, 0.0, 0.0]
        holding = self._motors_hold
        for wheel, nx, ny, nz, ex, ez, dx, dy, dz, lx, lz, coulomb in self._touching:
            spin = spins[wheel]
            # Velocity of the wheel's material at the contact point (chassis motion plus the spin about y),
            # and its part in the tangent plane: the slip.
            cx = ux + oy * dz - oz * dy + spin * ez
            cy = uy + oz * dx - ox * dz
            cz = uz + ox * dy - oy * dx - spin * ex
            along = cx * nx + cy * ny + cz * nz
            sx, sy, sz = cx - along * nx, cy - along * ny, cz - along * nz
            scale = -coulomb / sqrt(sx * sx + sy * sy + sz * sz + eps2)
            fx, fy, fz = scale * sx, scale * sy, scale * sz
            if coulomb > limits[wheel]:
                # Along the rolling direction the force may not exceed what the motor's torque limit holds
                # plus what stops the wheel's own spin within one step: past that an explicit force makes a
                # wheel at its torque limit overshoot into reverse slip and chatter.
                push = fx * lx + fz * lz
                bound = limits[wheel] + self._spin_masses[wheel] * abs(sx * lx + sz * lz) * inv_dt
                if abs(push) > bound:
                    cut = push - math.copysign(bound, push)
                    fx, fz = fx - cut * lx, fz - cut * lz
            mx += dy * fz - dz * fy
            my += dz * fx - dx * fz
            mz += dx * fy - dy * fx
            gx += fx
            gy += fy
            gz += fz
            if not holding:
                axle = ez * fx - ex * fz  # the torque about the wheel's axle
                axles[wheel] = axle
                my -= axle  # it reaches the chassis through the wheel (set on the wheel body below), not twice
        if not holding:
            # SERVO joints take no joint force, so the axle torque is a torque on the wheel body (about its y).
            for body, axle in zip(self._wheels, axles, strict=True):
                body.setExtTorque(np.array([0.0, axle, 0.0]), True)
        tau[0] = r0 * mx + r1 * my + r2 * mz
        tau[1] = r3 * mx + r4 * my + r5 * mz
        tau[2] = r6 * mx + r7 * my + r8 * mz
        tau[3] = r0 * gx + r1 * gy + r2 * gz
        tau[4] = r3 * gx + r4 * gy + r5 * gz
        tau[5] = r6 * gx + r7 * gy + r8 * gz


def _rotation(rx: float, ry: float, rz: float) -> tuple[float, ...]:
    """Row-major 3 x 3 rotation matrix of a rotation vector (Rodrigues)."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    kx, ky, kz = rx / angle, ry / angle, rz / angle
    s, c = math.sin(angle), math.cos(angle)
    t = 1.0 - c
    return (
        c + kx * kx * t,
        kx * ky * t - kz * s,
        kx * kz * t + ky * s,
        ky * kx * t + kz * s,
        c + ky * ky * t,
        ky * kz * t - kx * s,
        kz * kx * t - ky * s,
        kz * ky * t + kx * s,
        c + kz * kz * t,
    )
