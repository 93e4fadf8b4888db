"""Benchmark workloads behind ``mplog bench``: generated inputs and the measurements made on them.

One module per benchmark (``sim`` also holds ``mplog bench friction``, ``baseline`` serves ``dwa`` and
``mppi``); the command modules ``mplog/cli/bench*.py`` parse options, call one of these and print. The
planning benchmark is still ``mplog.planning.benchmark``.
"""
