"""Defaults that the command line shows in its help, defined here once and imported by the modules that use them.

This module imports nothing, so the CLI can build every command's options without loading numpy, scipy or
the modules that need them: ``mplog --help`` stays fast. The values belong to the modules named beside them,
which import them from here.
"""

from __future__ import annotations

# Consistency of executed motions (mplog.adapt.consistency).
DEFAULT_XY = 0.09
"""Metres: the 99th percentile of healthy end-position errors was 0.081 m (``mplog.adapt.consistency``)."""
DEFAULT_YAW = 0.17
"""Radians: the 99th percentile of healthy end-heading errors was 0.167 rad."""

# Voting on clusters while driving (mplog.adapt.voting.VotingSettings).
VOTE_CAP = 3
"""Votes never rise above this."""
DISABLE_AT = -2
"""A cluster whose votes fall to this (or below) is disabled."""
PROMOTE_AT = 2
"""A candidate whose votes reach this is promoted to a cluster the planner uses (its birth counts one)."""

# Runs in the simulator (mplog.sim.run_result, mplog.localization).
DEFAULT_XY_TOLERANCE = 0.25
"""Metres: a run succeeds when it really ends this close to the goal, without having touched an obstacle."""
DEFAULT_STOP_TOLERANCE = 0.15
"""Metres: every navigator stops when its own localization puts it this close to the goal (tighter than the
success radius, so that a few centimetres of localization error do not turn a stop into a miss)."""
LOCALIZATIONS = ("ground-truth", "wheel-odometry", "kiss-icp")
"""What ``mplog.localization.localizer_for`` builds: the simulator's pose, wheel odometry, KISS-ICP on the
simulated VLP-16."""

EXTRACT_LOCALIZATIONS = ("auto", "kiss-icp", "wheel-odometry", "fused")
"""Where an extracted trajectory comes from (``mplog.odometry.source``): ``kiss-icp`` and ``wheel-odometry``
mean what they mean to a navigator; ``fused`` is the lidar with the wheel odometry as its prior."""

# Clustering (mplog.primitives.cluster.ClusterSettings).
CLUSTER_METHODS = ("auto", "exact", "two-stage")
TWO_STAGE_ABOVE = 2000
"""MPs above which ``auto`` clusters in two stages. Chosen with ``mplog bench cluster``: exact AP took
2.5 s and 261 MB at 2000 MPs but 32 s and 913 MB at 5000 (N x N growth), while two-stage was
faster from 3000 MPs on and within 2% of exact's mean member distance at 5000."""
PRECLUSTERS = 2000
"""At most this many pre-clustering groups in two-stage mode (and at least four MPs per group on average)."""
CLUSTER_DAMPING = 0.9
"""Measured: 0.7 failed to converge in 1000 iterations at 30,000 and 100,000 MPs; 0.9 converged."""
CLUSTER_MAX_ITER = 1000

# Designed libraries (mplog.primitives.kinematic) and their export (mplog.primitives.export).
DEFAULT_SAMPLES = 5
"""K, the samples of an MP (the paper's 5), as extracted MPs have by default."""
DEFAULT_SAMPLE_DT = 0.2
"""Seconds per sample: 5 samples make the paper's 1 s primitive."""
DEFAULT_SPEEDS = (-0.3, 0.0, 0.25, 0.5, 0.75, 1.0)
"""Linear speeds (m/s) of the designed grid: teleoperation's range, with one reverse speed."""
DEFAULT_TURN_RATES = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
"""Yaw rates (rad/s) of the designed grid."""
EXPORT_FORMATS = ("nav2", "sbpl")
"""Planners a library can be exported for."""

# Experiments (mplog.experiments.arms).
ARM_NAMES = ("ours", "ours-no-adapt", "ours-paper", "ours-predict", "ours-designed", "ours-kept", "dwa", "mppi")
"""Every arm an experiment can run, in the order help lists them (``mplog.experiments.arms.ARMS`` holds them)."""
DEFAULT_ARMS = ("ours", "ours-no-adapt", "dwa")
"""The hard benchmark's arms unless told otherwise."""
METHOD_ARMS = ("ours", "dwa", "mppi")
"""Table I's and the suite's arms unless told otherwise: ours and the two baselines."""
HARD_WORLDS = ("warehouse", "office", "lab", "open", "yard")
"""The hard benchmark's worlds, in the order its scenarios take turns."""
HARD_FAMILIES = ("cap-one", "cap-both", "soft-tyre", "payload", "flat-battery", "low-friction", "compound", "mid-run")
"""The hard benchmark's fault families by command-line name (``mplog.experiments.hard.FAMILIES`` words them)."""
