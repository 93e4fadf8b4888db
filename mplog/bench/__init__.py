"""Benchmark workloads behind ``mplog bench``: generated inputs and the measurements made on them.

One module per benchmark (``sim`` also holds ``mplog bench friction``, ``baseline`` serves ``dwa`` and
``mppi``); the command modules ``mplog/cli/bench*.py`` parse options, call one of these and print. Each module
also renders its ``--output`` document as its row of the benchmarks page (``headline``); ``record`` adds the
machine, load, date and command to every such document, and ``page`` writes the page.
"""
