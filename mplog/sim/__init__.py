"""Simulation: the DART skid-steer robot and its faults, and what is built on it (lidar, teleop, log synthesis).

Nothing here is imported by ``import mplog.sim``; import the module you need (``mplog.sim.dart_robot``
pulls in DART).
"""
