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
keeps its speed. Nothing is drawn at random, so the same inputs give the same motion. The per-step force
arithmetic is compiled with numba (interpreted, it cost a third of the simulator's speed); it gives the
interpreted arithmetic's results bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numba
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
_NO_CONTACTS = np.zeros((0, 14))
_HOLD_MARGIN = 0.8
"""Below this fraction of its torque limit a wheel motor is taken to hold its commanded speed."""
_RADIAL_TOLERANCE = 0.2
"""A contact belongs to a wheel when its point's squared distance from the wheel's hub is within this fraction
of the radius squared; anything else (the chassis touching something) is left to DART."""


class TyreForces:
    """Computes the tangential wheel-ground forces before each DART step and sets them as joint forces.

    ``wheels`` are the wheel bodies (order fl fr rl rr, or left right), ``hubs`` their centres in the chassis frame (m),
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
        self._positions = skeleton.getPositions
        self._velocities = skeleton.getVelocities
        self._set_forces = skeleton.setForces
        self._tau = np.zeros(skeleton.getNumDofs())
        """The generalized forces handed to DART: the free joint's torque and force in the world, then the wheels'
        (zero: the SERVO motors set those)."""
        self._axles = np.zeros(len(wheels))
        """The ground's torque on each wheel's axle, set on the wheel bodies while the motors do not hold them."""
        self._wheels = list(wheels)
        self._axles_set = False
        self._hubs = np.array(hubs, dtype=float).reshape(-1, 3)
        self._mu_at = mu_at
        time_step = world.getTimeStep()
        self._eps2 = max(float(slip_regularization), REGULARIZATION_PER_STEP * time_step) ** 2
        self._inv_dt = 1.0 / time_step
        self._refresh_steps = max(1, round(CONTACT_REFRESH / time_step))
        refresh = self._refresh_steps * time_step
        self._load_blend = refresh / (LOAD_TIME_CONSTANT + refresh)
        self._joints = [wheel.getParentJoint() for wheel in wheels]
        self.set_ground(radii, friction)
        self.reset()

    def set_ground(self, radii: Sequence[float], friction: float, contact_radii: Sequence[float] | None = None) -> None:
        """The wheels' rolling radii (m) and the ground's friction coefficient where ``mu_at`` says nothing:
        a fault (a deflating tyre, a wet floor) may change them during a run. ``contact_radii`` are the wheels'
        sphere radii where they differ from the rolling ones (a soft tyre on a robot whose casters hold its hubs
        up keeps touching the ground). Call after the wheels' inertia and the motors' torque limits are set,
        since the spin masses and traction limits follow from them (both take effect at the next read of the
        contacts)."""
        self._radii = np.array(radii, dtype=float)
        self._contact_radii = self._radii if contact_radii is None else np.array(contact_radii, dtype=float)
        self._friction = float(friction)
        # Spin inertia over radius squared: the mass the ground feels along the rolling direction once the
        # motor is at its torque limit and no longer holds the wheel's speed.
        self._spin_masses = np.array([wheel.getInertia().getMoment()[1, 1] for wheel in self._wheels]) / (
            self._radii * self._radii
        )
        # Newtons at the tyre that the wheel motors' torque limits hold.
        self._traction_limits = np.array([joint.getForceUpperLimit(0) for joint in self._joints]) / self._radii

    def reset(self) -> None:
        """Forget the contacts and the smoothed loads (the robot was put somewhere else)."""
        self._loads = np.zeros(len(self._wheels))
        self._contacts = _NO_CONTACTS
        """One row per wheel contact, in the chassis frame (columns: ``_tyre_forces``)."""
        self._until_refresh = 0
        self._motors_hold = True

    def apply(self) -> None:
        """Set the robot's joint forces for the coming step: the tyre forces at the wheels' contacts.

        Runs before every DART step, so it keeps to three calls into DART (the positions, the velocities, the
        forces) around one compiled function; the contacts are read from DART every CONTACT_REFRESH."""
        positions = self._positions()
        if self._until_refresh == 0:
            self._read_contacts(positions)
            self._until_refresh = self._refresh_steps
        self._until_refresh -= 1
        tau, contacts = self._tau, self._contacts
        axles_set = len(contacts) > 0 and not self._motors_hold
        if len(contacts):
            _tyre_forces(positions, self._velocities(), contacts, self._eps2, self._inv_dt, axles_set, tau, self._axles)
        else:
            tau[:6] = 0.0
        if axles_set:
            # SERVO joints take no joint force, so the axle torque is a torque on the wheel body (about its y).
            for body, axle in zip(self._wheels, self._axles.tolist(), strict=True):
                body.setExtTorque(np.array([0.0, axle, 0.0]), True)
        elif self._axles_set:
            for body in self._wheels:
                body.setExtTorque(_ZERO, True)
        self._axles_set = axles_set
        self._set_forces(tau)

    def _read_contacts(self, positions: FloatArray) -> None:
        """Which wheels touch the ground, with what normal and load, from DART's last collision result, with
        the robot at ``positions`` (the free joint's rotation vector and translation first)."""
        # DART's wheel contacts are frictionless, so the contact force is the normal force.
        found = np.array([c.force.tolist() + c.point.tolist() for c in self._collisions().getContacts()])
        found, raw = _wheel_contacts(positions, found.reshape(-1, 6), self._hubs, self._contact_radii)
        shares = _load_shares(raw, self._loads, self._load_blend)
        if self._mu_at is None:
            mus = np.full(len(found), self._friction)
        else:
            # A patch (NaN where there is none) applies where it is below the tyres' own friction, as DART would
            # combine two shapes' coefficients.
            patch = np.asarray(self._mu_at(found[:, 2:4]), dtype=float).reshape(-1)
            mus = np.fmin(patch, self._friction)
        self._contacts, self._motors_hold = _contact_rows(
            positions, found, mus, shares, self._hubs, self._radii, self._traction_limits, self._spin_masses
        )


@numba.njit(cache=True)
def _wheel_contacts(
    positions: FloatArray, found: FloatArray, hubs: FloatArray, radii: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The wheel contacts among DART's contacts ``found`` (rows: force, point, in the world) with the robot at
    ``positions``: rows of wheel (order fl fr rl rr, or left right for two wheels), normal force, contact point x,
    y and unit normal (from the ground to the hub), and the normal force summed per wheel."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = _rotation(positions[0], positions[1], positions[2])
    ox, oy, oz = positions[3], positions[4], positions[5]
    rows = np.empty((len(found), 7))
    raw = np.zeros(len(hubs))
    count = 0
    for fx, fy, fz, px, py, pz in found:
        normal = math.sqrt(fx * fx + fy * fy + fz * fz)
        if normal < 1e-9:
            continue
        dx, dy, dz = px - ox, py - oy, pz - oz
        # The wheel on whose quarter of the chassis (half, for two wheels) the point lies, if on its tyre.
        side = 0 if r1 * dx + r4 * dy + r7 * dz > 0 else 1
        wheel = side if len(hubs) == 2 else (0 if r0 * dx + r3 * dy + r6 * dz > 0 else 2) + side
        hx, hy, hz = hubs[wheel, 0], hubs[wheel, 1], hubs[wheel, 2]
        ex = dx - r0 * hx - r1 * hy - r2 * hz  # the contact point from the wheel's hub
        ey = dy - r3 * hx - r4 * hy - r5 * hz
        ez = dz - r6 * hx - r7 * hy - r8 * hz
        radius = radii[wheel]
        if abs(ex * ex + ey * ey + ez * ez - radius * radius) > _RADIAL_TOLERANCE * radius * radius:
            continue
        sign = 1.0 if fx * ex + fy * ey + fz * ez < 0 else -1.0  # the normal points from the ground to the hub
        raw[wheel] += normal
        rows[count, 0], rows[count, 1], rows[count, 2], rows[count, 3] = wheel, normal, px, py
        rows[count, 4], rows[count, 5], rows[count, 6] = sign * fx / normal, sign * fy / normal, sign * fz / normal
        count += 1
    return rows[:count], raw


@numba.njit(cache=True)
def _load_shares(raw: FloatArray, loads: FloatArray, blend: float) -> FloatArray:
    """Per wheel, the factor that turns DART's normal forces (summed per wheel in ``raw``) into the load
    its tyre carries: shared as equally stiff tyres share it, and smoothed over LOAD_TIME_CONSTANT (``loads``,
    updated in place, moves by ``blend`` of the way to the shared loads).

    Four rigid contacts under a rigid chassis are statically indeterminate: DART's contact solver returns
    one of many load sets with the same total force and moments, jumping between the diagonal pairs.
    Tyres of equal stiffness take the set of least squares, which for four wheels at the corners of a
    rectangle is DART's set minus its diagonal (warp) part. Rigid contacts also move the load between
    the axles within one step of a traction change, which with friction computed from earlier loads rocks
    the load front to back; a tyre's vertical compliance makes that take time, the smoothing.
    """
    target = raw.copy()  # three wheels or fewer on the ground, or two on casters: as DART shares them
    if len(raw) == 4 and raw[0] and raw[1] and raw[2] and raw[3]:
        fl, fr, rl, rr = raw[0], raw[1], raw[2], raw[3]
        warp = 0.25 * (fl - fr - rl + rr)
        target[0], target[1] = max(fl - warp, 0.0), max(fr + warp, 0.0)
        target[2], target[3] = max(rl + warp, 0.0), max(rr - warp, 0.0)
    shares = np.zeros(len(raw))
    for i in range(len(raw)):
        loads[i] = loads[i] + blend * (target[i] - loads[i])
        if raw[i] > 0:
            shares[i] = loads[i] / raw[i]
    return shares


@numba.njit(cache=True)
def _contact_rows(
    positions: FloatArray,
    found: FloatArray,
    mus: FloatArray,
    shares: FloatArray,
    hubs: FloatArray,
    radii: FloatArray,
    limits: FloatArray,
    spin_masses: FloatArray,
) -> tuple[FloatArray, bool]:
    """The rows ``_tyre_forces`` works from, one per wheel contact of ``_wheel_contacts`` with friction ``mus``
    and load shares ``shares`` per wheel, and whether the motors hold their wheels' speeds."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = _rotation(positions[0], positions[1], positions[2])
    rows = np.empty((len(found), 14))
    # While every tyre's friction torque stays well inside its motor's torque limit, the motors hold
    # the wheel speeds whatever the ground does, so the torque the ground puts on the axles cannot
    # change the motion (the SERVO constraint takes it all): it is then left out, which saves four
    # calls into DART a step. The margin covers the torque that spins the wheel itself up.
    hold = True
    for i in range(len(found)):
        wheel = int(found[i, 0])
        normal, nx, ny, nz, mu = found[i, 1], found[i, 4], found[i, 5], found[i, 6], mus[i]
        # In the chassis frame: the normal, the contact point from the hub (a sphere touches one radius
        # from its hub against the normal) and from the chassis origin, and the rolling direction.
        bx, by, bz = r0 * nx + r3 * ny + r6 * nz, r1 * nx + r4 * ny + r7 * nz, r2 * nx + r5 * ny + r8 * nz
        radius = radii[wheel]
        ex, ey, ez = -radius * bx, -radius * by, -radius * bz
        roll = math.hypot(bz, bx)
        lx, lz = (bz / roll, -bx / roll) if roll > 1e-9 else (1.0, 0.0)
        coulomb = mu * normal * shares[wheel]
        limit = limits[wheel]
        hold = hold and coulomb <= _HOLD_MARGIN * limit
        row = rows[i]
        row[0], row[1], row[2], row[3], row[4] = bx, by, bz, ex, ez
        row[5], row[6], row[7] = hubs[wheel, 0] + ex, hubs[wheel, 1] + ey, hubs[wheel, 2] + ez
        row[8], row[9], row[10], row[11], row[12] = lx, lz, coulomb, wheel, limit
        # The rolling direction's bound matters only where the Coulomb bound exceeds the traction limit.
        row[13] = spin_masses[wheel] if coulomb > limit else -1.0
    return rows, hold


@numba.njit(cache=True)
def _tyre_forces(
    positions: FloatArray,
    velocities: FloatArray,
    contacts: FloatArray,
    eps2: float,
    inv_dt: float,
    with_axles: bool,
    tau: FloatArray,
    axles: FloatArray,
) -> None:
    """Put in ``tau[:6]`` the free joint's generalized forces (torque about and force at the chassis origin, in
    the world) of the tyre forces at every wheel contact, from the robot's present ``positions`` and
    ``velocities``; ``with_axles`` (the motors do not hold their wheels), also put in ``axles`` the ground's
    torque on each wheel's axle.

    A row of ``contacts``, in the chassis frame: the normal (out of the ground); the contact point from the hub
    (x, z) and from the chassis origin; the rolling direction (x, z); the Coulomb bound mu * N; the wheel; its
    traction limit (N) and spin mass (kg; negative where the Coulomb bound is inside the traction limit).
    Worked in the chassis frame, where the hubs, the wheel axis (y) and, between two reads of the contacts, the
    contact points stand still. Compiled: it runs before every DART step."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = _rotation(positions[0], positions[1], positions[2])
    wx, wy, wz, vx, vy, vz = velocities[0], velocities[1], velocities[2], velocities[3], velocities[4], velocities[5]
    # The chassis' angular and linear velocity in its own frame.
    ox, oy, oz = r0 * wx + r3 * wy + r6 * wz, r1 * wx + r4 * wy + r7 * wz, r2 * wx + r5 * wy + r8 * wz
    ux, uy, uz = r0 * vx + r3 * vy + r6 * vz, r1 * vx + r4 * vy + r7 * vz, r2 * vx + r5 * vy + r8 * vz
    mx = my = mz = gx = gy = gz = 0.0  # torque about and force at the chassis origin, chassis frame
    axles[:] = 0.0
    for row in contacts:
        nx, ny, nz, ex, ez, dx, dy, dz, lx, lz, coulomb = (
            row[0],
            row[1],
            row[2],
            row[3],
            row[4],
            row[5],
            row[6],
            row[7],
            row[8],
            row[9],
            row[10],
        )
        wheel = int(row[11])
        spin = velocities[6 + wheel]
        # Velocity of the wheel's material at the contact point (chassis motion plus the spin about y),
        # and its part in the tangent plane: the slip.
        cx = ux + oy * dz - oz * dy + spin * ez
        cy = uy + oz * dx - ox * dz
        cz = uz + ox * dy - oy * dx - spin * ex
        along = cx * nx + cy * ny + cz * nz
        sx, sy, sz = cx - along * nx, cy - along * ny, cz - along * nz
        scale = -coulomb / math.sqrt(sx * sx + sy * sy + sz * sz + eps2)
        fx, fy, fz = scale * sx, scale * sy, scale * sz
        if row[13] >= 0.0:
            # Along the rolling direction the force may not exceed what the motor's torque limit holds
            # plus what stops the wheel's own spin within one step: past that an explicit force makes a
            # wheel at its torque limit overshoot into reverse slip and chatter.
            push = fx * lx + fz * lz
            bound = row[12] + row[13] * abs(sx * lx + sz * lz) * inv_dt
            if abs(push) > bound:
                cut = push - math.copysign(bound, push)
                fx, fz = fx - cut * lx, fz - cut * lz
        mx += dy * fz - dz * fy
        my += dz * fx - dx * fz
        mz += dx * fy - dy * fx
        gx += fx
        gy += fy
        gz += fz
        if with_axles:
            axle = ez * fx - ex * fz  # the torque about the wheel's axle
            axles[wheel] = axle
            my -= axle  # it reaches the chassis through the wheel (set on the wheel body), not twice
    tau[0] = r0 * mx + r1 * my + r2 * mz
    tau[1] = r3 * mx + r4 * my + r5 * mz
    tau[2] = r6 * mx + r7 * my + r8 * mz
    tau[3] = r0 * gx + r1 * gy + r2 * gz
    tau[4] = r3 * gx + r4 * gy + r5 * gz
    tau[5] = r6 * gx + r7 * gy + r8 * gz


@numba.njit(cache=True)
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
