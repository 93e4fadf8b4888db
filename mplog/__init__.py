"""mplog: learn how a mobile robot really moves from its logs, plan with those motions, verify under faults."""

__version__ = "0.1.0"
