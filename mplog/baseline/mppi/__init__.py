"""Nav2's MPPI controller and the navigation around it, the baseline a Nav2 user would run today."""

from mplog.baseline.mppi.navigator import run_mppi

__all__ = ["run_mppi"]
