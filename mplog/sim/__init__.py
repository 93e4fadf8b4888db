"""Simulation: the DART robot with faults, the simulated VLP-16, scripted teleop and log synthesis."""
