"""Experiments: the paper's Table I (``table1``) and the randomized suite beyond it (``suite``).

Both learn the healthy library once (``healthy_log``: synthesize, extract, cluster, cached), then run the
normal-navigation baseline and the adaptive MP navigator on the same tasks (``runner``) and write tables,
JSON and figures (``figures``).
"""
