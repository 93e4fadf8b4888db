"""The robot in DART: a four-wheel skid steer, or a differential drive on casters, on the floor and ramps among
the world's obstacles.

The chassis is a box of the robot's footprint and mass (a payload fault adds a point mass to it);
the wheels are spheres (cylinder wheels make the motion depend on the time step) on revolute joints
driven by SERVO actuators, whose velocity limits carry the wheel speed caps and whose force limits
carry the torque limit. A differential drive has one such wheel a side on an axle through base_link and
rests on its casters: spheres fixed to the chassis with no friction, as a ball caster rolls any way. DART
keeps the wheels' contacts with the ground rigid but frictionless; the friction is a tyre model
(``mplog.sim.tyre``: isotropic Coulomb friction at each contact, from DART's normal force) applied before every
step, because DART's own friction pyramid follows the world axes and would make the robot turn faster square
to them than at 45 degrees. Twist commands go through the robot's own controller
(``mplog.sim.controller``), which knows nothing of the faults. Only the chassis collides with
obstacles, so the collision the record reports is the footprint the planners use touching something.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import dartpy as dart
import numpy as np
from scipy.spatial.transform import Rotation

from mplog.errors import InputError
from mplog.geometry import FloatArray, se2_to_se3, se2_transform_points, se3_to_se2
from mplog.robot import Robot
from mplog.sim.controller import TwistController
from mplog.sim.faults import WHEELS, Faults
from mplog.sim.record import SimRecord
from mplog.sim.terrain import add_terrain, standing_pose
from mplog.sim.tyre import TyreForces
from mplog.timeseries import Commands
from mplog.world import World

GRAVITY = 9.81
SIDE_WHEELS = ("left", "right")
"""A differential drive's wheels; it takes the front wheels' faults (``wheel_radius_scale_fl`` is its left)."""
_SPAWN_GAP = 0.001
"""Metres between the lowest wheel and the floor when the robot is placed; it drops onto the floor."""
CASTER_MASS = 0.01
"""kg of each caster."""
BODY_CLEARANCE = 0.005
"""Metres at least between the chassis box and the floor."""
_SETTLE_TIME = 0.2
"""Seconds the robot stands still after a reset before the clock starts, so runs start at rest."""
_RAMP_STEP = 0.01
"""Seconds between updates of a fault that ramps in (``Faults.change_times``)."""


class SkidSteerSim:
    """A DART simulation of one robot driven by twist commands; it draws nothing at random, so the same
    inputs give the same record.

    ``time_step`` is DART's step (s); the record holds one sample every ``record_interval`` seconds
    (a multiple of the step). Poses are base_link in the world frame; the clock starts at 0 at reset.
    """

    def __init__(
        self,
        robot: Robot,
        world: World | None = None,
        faults: Faults | None = None,
        time_step: float = 0.002,
        start: Sequence[float] = (0.0, 0.0, 0.0),
        record_interval: float = 0.01,
    ) -> None:
        if not (math.isfinite(time_step) and 0 < time_step <= 0.02):
            raise InputError(f"sim time step {time_step} s is outside (0, 0.02]")
        every = record_interval / time_step
        if not (record_interval > 0 and round(every) >= 1 and abs(every - round(every)) < 1e-6):
            raise InputError(f"record interval {record_interval} s must be a multiple of the {time_step} s time step")
        self.robot = robot
        self.world = world
        self.faults = faults or Faults()
        self.time_step = float(time_step)
        self.record_interval = float(record_interval)
        self.start = _check_start(start)
        _check_wheels(robot, self.faults)
        self._record_every = round(every)
        self._controller = TwistController(robot)
        self._fault_changes = self.faults.change_times(_RAMP_STEP)
        self._build()
        self.reset(self.start)

    # -- building the DART world -------------------------------------------------------------------

    def _build(self) -> None:
        r, f = self.robot, self.faults.at(0.0, self.robot.max_wheel_speed)
        self._dart = dart.simulation.World()
        self._dart.setGravity([0.0, 0.0, -GRAVITY])
        self._dart.setTimeStep(self.time_step)

        # The floor and the obstacles are bodies of one fixed skeleton, so they never collide with each other.
        env = dart.dynamics.Skeleton("environment")
        _, floor = env.createWeldJointAndBodyNodePair()
        floor.setName("floor")
        _add_shape(floor, dart.dynamics.BoxShape([1000.0, 1000.0, 1.0]), (0.0, 0.0, -0.5), 0.0, f.friction)
        self._obstacles = None
        if self.world is not None and (self.world.boxes or self.world.cylinders):
            _, obstacles = env.createWeldJointAndBodyNodePair(floor)
            obstacles.setName("obstacles")
            for b in self.world.boxes:
                shape = dart.dynamics.BoxShape(list(b.size))
                _add_shape(obstacles, shape, (*b.center, 0.5 * b.size[2]), b.yaw, f.friction)
            for c in self.world.cylinders:
                shape = dart.dynamics.CylinderShape(c.radius, c.height)
                _add_shape(obstacles, shape, (*c.center, 0.5 * c.height), 0.0, f.friction)
            self._obstacles = obstacles
        if self.world is not None:
            add_terrain(floor, self.world, f.friction)
        self._dart.addSkeleton(env)

        skel = dart.dynamics.Skeleton("robot")
        self._base_joint, chassis = skel.createFreeJointAndBodyNodePair()
        chassis.setName("base_link")
        box = dart.dynamics.BoxShape([r.length, r.width, r.height])
        _add_shape(chassis, box, _body_centre(r), 0.0, f.friction)
        self._chassis = chassis

        self._joints = []
        self._wheels = []
        self._wheel_shapes = []
        names = WHEELS if r.drive == "skid-steer" else SIDE_WHEELS
        hubs = r.wheel_hubs.tolist()
        for wheel, hub in zip(names, hubs, strict=True):
            props = dart.dynamics.RevoluteJointProperties()
            props.mName = f"{wheel}_wheel_joint"
            props.mAxis = [0.0, 1.0, 0.0]  # +y: a positive speed rolls the robot forward
            mount = dart.math.Isometry3()
            mount.set_translation(hub)
            props.mT_ParentBodyToJoint = mount
            joint, body = skel.createRevoluteJointAndBodyNodePair(chassis, props)
            body.setName(f"{wheel}_wheel")
            # DART keeps the wheel's contacts rigid but frictionless; the tyre model adds the friction.
            shape = dart.dynamics.SphereShape(r.wheel_radius)
            _add_shape(body, shape, (0.0, 0.0, 0.0), 0.0, 0.0)
            joint.setActuatorType(dart.dynamics.ActuatorType.SERVO)
            self._joints.append(joint)
            self._wheels.append(body)
            self._wheel_shapes.append(shape)
        self._casters = [_add_caster(skel, chassis, k, x, y, radius, r) for k, (x, y, radius) in enumerate(r.casters)]
        self._dart.addSkeleton(skel)
        self._robot_skel = skel
        # Every shape but the wheels and the terrain (patches keep their own) takes the fault's friction from
        # DART; the wheels' comes from the tyres, which read the patches through ``World.friction_at``.
        own_friction = {body.getName() for body in (*self._wheels, *self._casters)} | {"terrain"}
        self._frictions = [
            node.getDynamicsAspect()
            for skeleton in (env, skel)
            for node in (skeleton.getShapeNode(i) for i in range(skeleton.getNumShapeNodes()))
            if node.getBodyNodePtr().getName() not in own_friction
        ]
        radii = [r.wheel_radius * scale for scale in self._per_wheel(f.wheel_radius_scales)]
        patches = self.world.friction_at if self.world is not None and self.world.patches else None
        self._tyres = TyreForces(self._dart, skel, self._wheels, hubs, radii, f.friction, mu_at=patches)
        self._apply_faults(f)

        if self._obstacles is not None:
            # Sphere wheels stick out of the footprint sideways; the chassis box is the footprint.
            blacklist = self._dart.getConstraintSolver().getCollisionOption().collisionFilter
            for body in (*self._wheels, *self._casters):
                blacklist.addBodyNodePairToBlackList(body, self._obstacles)

    def _apply_faults(self, f: Faults) -> None:
        """Put fault values (without a schedule) into the DART world: the wheel joints' speed and torque limits,
        the wheels' radii, the chassis' payload and the friction of every shape."""
        r = self.robot
        torque = r.max_wheel_torque * f.torque_scale
        caps, scales = self._per_wheel(f.wheel_speed_caps), self._per_wheel(f.wheel_radius_scales)
        parts = zip(self._joints, self._wheels, self._wheel_shapes, caps, scales, strict=True)
        for joint, body, shape, cap, scale in parts:
            joint.setForceUpperLimit(0, torque)
            joint.setForceLowerLimit(0, -torque)
            top = r.max_wheel_speed if cap is None else min(cap, r.max_wheel_speed)
            joint.setVelocityUpperLimit(0, top)
            joint.setVelocityLowerLimit(0, -top)
            radius = r.wheel_radius * (scale if r.drive == "skid-steer" else 1.0)
            if shape.getRadius() != radius:
                shape.setRadius(radius)
            body.setInertia(_wheel_inertia(r.wheel_mass, radius))
        self._chassis.setInertia(_chassis_inertia(r, f))
        for aspect in self._frictions:
            aspect.setFrictionCoeff(f.friction)
        rolling = [r.wheel_radius * scale for scale in scales]
        if r.drive == "skid-steer":
            self._tyres.set_ground(rolling, f.friction)
        else:
            # The casters hold the hubs at their height: a soft tyre still touches the ground and rolls smaller.
            self._tyres.set_ground(rolling, f.friction, contact_radii=[r.wheel_radius] * len(rolling))

    def _per_wheel(self, values: tuple) -> tuple:
        """Per-wheel fault values (order fl fr rl rr) for this robot's wheels: all four for a skid steer, the front
        pair (left, right) for a differential drive, whose rear values must be the healthy ones."""
        if self.robot.drive == "skid-steer":
            return values
        return values[:2]

    # -- state ----------------------------------------------------------------------------------

    def reset(self, start: Sequence[float] | None = None) -> None:
        """Put the robot at rest at ``start`` (x, y, yaw; default the constructor's) and restart the clock."""
        if start is not None:
            self.start = _check_start(start)
        x, y, yaw = self.start
        r = self.robot
        if self.world is not None:
            hl, hw, c = 0.5 * r.length, 0.5 * r.width, r.body_offset
            grid = np.stack(np.meshgrid(np.linspace(c - hl, c + hl, 5), np.linspace(-hw, hw, 5)), axis=-1).reshape(
                -1, 2
            )
            if self.world.overlaps_square(se2_transform_points(self.start, grid), 0.0).any():
                raise InputError(f"sim start pose ({x:g}, {y:g}, {yaw:g}) puts the robot inside an obstacle")
        at_start = self.faults.at(0.0, r.max_wheel_speed)
        if self.faults.schedule:
            self._apply_faults(at_start)
        lowest = max(at_start.wheel_radius_scales) * r.wheel_radius
        z = r.chassis_height - r.wheel_radius + lowest + _SPAWN_GAP
        self._robot_skel.resetPositions()
        self._robot_skel.resetVelocities()
        self._base_joint.setTransform(dart.math.Isometry3(standing_pose(self.world, r, self.start, z)))
        self._controller.reset()
        for joint in self._joints:
            joint.setCommand(0, 0.0)
        self._tyres.reset()
        for _ in range(round(_SETTLE_TIME / self.time_step)):
            self._tyres.apply()
            self._dart.step(False)
        self._dart.setTime(0.0)
        self._steps = 0
        self._next_change = 0
        self._last_cmd = [0.0] * len(self._joints)
        self._hit = False
        skel = self._robot_skel
        self._samples = [(0.0, skel.getPositions(), self._last_cmd, skel.getVelocities(), False)]
        self._cached_record: SimRecord | None = None

    @property
    def time(self) -> float:
        """Simulated seconds since the last reset."""
        return self._steps * self.time_step

    @property
    def pose_se3(self) -> FloatArray:
        """base_link in the world frame, 4 x 4."""
        return np.array(self._chassis.getWorldTransform().matrix())

    @property
    def pose(self) -> tuple[float, float, float]:
        """x, y, yaw of base_link in the world."""
        x, y, yaw = se3_to_se2(self.pose_se3)
        return float(x), float(y), float(yaw)

    @property
    def wheel_speeds(self) -> FloatArray:
        """Actual wheel speeds (4,) in rad/s, order fl fr rl rr."""
        return np.array([joint.getVelocity(0) for joint in self._joints])

    @property
    def record(self) -> SimRecord:
        """Everything recorded since the last reset."""
        if self._cached_record is None:
            self._cached_record = _to_record(self._samples)
        return self._cached_record

    # -- driving --------------------------------------------------------------------------------

    def step(self, v: float, w: float, duration: float) -> SimRecord:
        """Hold one twist set point (m/s, rad/s) for ``duration`` seconds (rounded to whole steps).

        Returns the samples of this call, starting with the one at (or just before) its start.
        """
        if not (math.isfinite(v) and math.isfinite(w)):
            raise InputError(f"sim command v={v}, w={w} is not finite")
        n = self._steps_for(duration)
        return self._run(np.broadcast_to(np.array([v, w], dtype=float), (n, 2)))

    def drive(self, commands: Commands, until: float) -> SimRecord:
        """Replay ``commands`` (times on the sim clock, zero-order hold, zero before the first) up to ``until``.

        Returns the samples of this call, starting with the one at (or just before) its start.
        """
        n = self._steps_for(until - self.time)
        # The command in force during each step is the one at the step's start; the nanosecond guards
        # against a command stamped exactly on a step boundary landing one step late through rounding.
        step_starts = (self._steps + np.arange(n)) * self.time_step + 1e-9
        return self._run(commands.at(step_starts))

    def _steps_for(self, duration: float) -> int:
        if not (math.isfinite(duration) and duration > 0):
            raise InputError(f"sim: cannot drive for {duration} s; give a positive duration (or a later end time)")
        n = round(duration / self.time_step)
        if n < 1:
            raise InputError(f"sim: {duration} s is shorter than one {self.time_step} s time step")
        return n

    def _run(self, targets: FloatArray) -> SimRecord:
        first = len(self._samples) - 1
        wheel_cmds = self._controller.wheel_commands(targets, self.time_step)[:, : len(self._joints)].tolist()
        # The loop runs once per DART step: keep it to local names and cheap calls.
        joints, step, every, dt = self._joints, self._dart.step, self._record_every, self.time_step
        tyres = self._tyres.apply
        skel, samples = self._robot_skel, self._samples
        obstacles = self._obstacles
        collisions = self._dart.getLastCollisionResult
        steps, last, hit = self._steps, self._last_cmd, self._hit
        changes, k = self._fault_changes, self._next_change
        change_at = changes[k] if k < len(changes) else math.inf
        for cmd in wheel_cmds:
            if steps * dt >= change_at - 1e-9:
                while k < len(changes) and changes[k] <= steps * dt + 1e-9:
                    k += 1
                change_at = changes[k] if k < len(changes) else math.inf
                self._apply_faults(self.faults.at(steps * dt + 1e-9, self.robot.max_wheel_speed))
            if cmd != last:
                for joint, speed in zip(joints, cmd, strict=True):
                    joint.setCommand(0, speed)
                last = cmd
            tyres()
            step(False)
            steps += 1
            if obstacles is not None and not hit:
                hit = collisions().inCollision(obstacles)
            if steps % every == 0:
                samples.append((steps * dt, skel.getPositions(), last, skel.getVelocities(), hit))
                hit = False
        self._steps, self._last_cmd, self._hit, self._next_change = steps, last, hit, k
        self._cached_record = None
        return _to_record(samples[first:])


def _to_record(samples: list[tuple[float, FloatArray, list[float], FloatArray, bool]]) -> SimRecord:
    """Skeleton states (positions: free joint rotation vector, translation, wheel angles) as a record; a
    differential drive's two wheels fill both columns of their side."""
    t, per_sample, cmd, velocities, hit = zip(*samples, strict=True)
    positions = np.stack(per_sample)
    pose = np.zeros((len(t), 4, 4))
    pose[:, :3, :3] = Rotation.from_rotvec(positions[:, :3]).as_matrix()
    pose[:, :3, 3] = positions[:, 3:6]
    pose[:, 3, 3] = 1.0
    commanded = np.array(cmd)
    sides = slice(6, 6 + commanded.shape[1])
    actual = np.stack(velocities)[:, sides]
    if commanded.shape[1] == 2:
        commanded, actual = commanded[:, [0, 1, 0, 1]], actual[:, [0, 1, 0, 1]]
    return SimRecord(np.array(t), pose, commanded, actual, np.array(hit))


def _check_wheels(robot: Robot, faults: Faults) -> None:
    """A differential drive has one wheel a side: its faults are the front wheels' (fl left, fr right)."""
    if robot.drive == "skid-steer":
        return
    rear = [f"wheel_radius_scale_{w}" for w in ("rl", "rr")]
    given = [name for name in rear if getattr(faults, name) != 1.0] + [
        s.name for s in faults.schedule if s.name in rear
    ]
    if given:
        raise InputError(
            f"{robot.name} is a differential drive with one wheel a side: it has no {given[0].rsplit('_', 1)[1]} "
            "wheel; give wheel_radius_scale_fl for its left wheel, wheel_radius_scale_fr for its right"
        )


def _check_start(start: Sequence[float]) -> tuple[float, float, float]:
    try:
        x, y, yaw = (float(s) for s in start)
    except (TypeError, ValueError):
        raise InputError(f"sim start pose {start!r} is not three numbers x, y, yaw") from None
    if not all(math.isfinite(s) for s in (x, y, yaw)):
        raise InputError(f"sim start pose {start!r} is not finite")
    return x, y, yaw


def _add_shape(body, shape, xyz: Sequence[float], yaw: float, friction: float) -> None:
    """A colliding shape on ``body`` at ``xyz`` (m) turned by ``yaw`` about z, with a friction coefficient."""
    node = body.createShapeNode(shape)
    node.setRelativeTransform(dart.math.Isometry3(se2_to_se3([xyz[0], xyz[1], yaw], xyz[2])))
    node.createCollisionAspect()
    node.createDynamicsAspect().setFrictionCoeff(friction)


def _add_caster(skel, chassis, k: int, x: float, y: float, radius: float, robot: Robot):  # -> BodyNode
    """A frictionless sphere fixed under the chassis at (x, y), touching the floor when the wheels do."""
    joint, body = skel.createWeldJointAndBodyNodePair(chassis)
    mount = dart.math.Isometry3()
    mount.set_translation([x, y, radius - robot.chassis_height])
    joint.setTransformFromParentBodyNode(mount)
    joint.setName(f"caster_{k}_joint")
    body.setName(f"caster_{k}")
    _add_shape(body, dart.dynamics.SphereShape(radius), (0.0, 0.0, 0.0), 0.0, 0.0)
    # A caster weighs next to nothing; DART's default body (1 kg, 1 kg m^2) would make the robot sluggish to turn.
    body.setInertia(
        dart.dynamics.Inertia(CASTER_MASS, [0.0, 0.0, 0.0], 0.4 * CASTER_MASS * radius * radius * np.eye(3))
    )
    return body


def _body_centre(robot: Robot) -> tuple[float, float, float]:
    """The chassis box's centre in base_link: ``body_offset`` ahead, and at base_link's height unless that would
    put the box's bottom within BODY_CLEARANCE of the floor (a low robot's body stands on its wheels)."""
    z = max(0.0, 0.5 * robot.height - robot.chassis_height + BODY_CLEARANCE)
    return robot.body_offset, 0.0, z


def _chassis_inertia(robot: Robot, faults: Faults) -> dart.dynamics.Inertia:
    """A uniform box of the robot's mass centred on the body (``_body_centre``), plus the payload as a point
    mass."""
    m, p = robot.mass, faults.payload_kg
    lx, ly, lz = robot.length, robot.width, robot.height
    box = (m / 12.0) * np.diag([ly * ly + lz * lz, lx * lx + lz * lz, lx * lx + ly * ly])
    offset = np.asarray(faults.payload_offset)
    body = np.array(_body_centre(robot))
    total = m + p
    com = (m * body + p * offset) / total

    def shifted(mass: float, d: FloatArray) -> FloatArray:
        return mass * (float(d @ d) * np.eye(3) - np.outer(d, d))

    inertia = box + shifted(m, body - com) + shifted(p, offset - com)
    return dart.dynamics.Inertia(total, com, inertia)


def _wheel_inertia(mass: float, radius: float) -> dart.dynamics.Inertia:
    """A thin disc of the wheel's mass: spin about y, tumble about x and z."""
    spin, tumble = 0.5 * mass * radius * radius, 0.25 * mass * radius * radius
    return dart.dynamics.Inertia(mass, [0.0, 0.0, 0.0], np.diag([tumble, spin, tumble]))
