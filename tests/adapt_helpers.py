"""A small library learned the honest way for the adaptation tests: constant commands driven on the healthy DART
robot, each observed after a pre-roll at the same command, so its exemplars are what a healthy robot really does."""

from __future__ import annotations

import numpy as np

from mplog.adapt.verify import observed_primitive
from mplog.primitives.library import Library
from mplog.robot import Robot

COMMANDS = [(v, w) for v in (0.3, 0.6) for w in (-1.0, -0.5, 0.0, 0.5, 1.0)] + [(0.0, 1.0), (0.0, -1.0)]


def observed_library(commands: list[tuple[float, float]] = COMMANDS, pre_roll: float = 0.6) -> Library:
    """One cluster per command, K = 5 samples of 0.2 s, observed on a bare floor (kind ``learned``)."""
    from mplog.sim.dart_robot import SkidSteerSim

    robot = Robot.load("jackal")
    sim = SkidSteerSim(robot)
    library = Library(clusters=[], robot=robot, kind="learned")
    dt = np.full(5, 0.2)
    for v, w in commands:
        sim.reset()
        sim.step(v, w, pre_roll)
        start, poses = np.array(sim.pose), []
        for step in dt:
            sim.step(v, w, float(step))
            poses.append(sim.pose)
        library.add_cluster(observed_primitive(np.tile([v, w], (5, 1)), dt, start, np.array(poses)))
    return library
