"""Adapting to how the robot really moves: consistency checks, voting, open-loop verification, navigation."""
