"""Degradation reports: how the robot really responds to its commands, judged and shown to people."""
