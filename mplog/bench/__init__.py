"""Benchmark workloads behind ``mplog bench``: generated inputs and the measurements made on them.

One module per benchmark (``sim`` also holds ``mplog bench friction``, ``baseline`` serves ``dwa`` and
``mppi``), each with a ``<command>_bench`` function that runs it and returns what the command prints and writes
(``record.Measured``); the command line (``mplog/cli/bench.py``) parses the options, calls it and prints. Each module
also renders its ``--output`` document as its row of the benchmarks page (``headline``); ``record`` adds the
machine, load, date and command to every such document, and ``page`` writes the page. ``bag_variants`` (the
storages ``fuzz`` damages) and ``peers`` (OMPL beside ``plan``) serve one benchmark each.
"""
