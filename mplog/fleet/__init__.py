"""A fleet, not a robot: many robots' logs processed on a Dask cluster, tracked over days.

``inputs`` says which logs belong to which robot and when they were recorded; ``store`` keeps one folder
per log keyed by its content and the settings; ``engine`` runs one task per log on ``dask.distributed``;
``series`` and ``report`` turn the per-log estimates into each robot's history, onsets and alerts;
``library`` clusters each robot's motion primitives from all its logs.
"""
