"""A fleet, not a robot: many robots' logs processed on a Dask cluster, tracked over days.

``inputs`` says which logs belong to which robot and when they were recorded; ``store`` keeps one folder
per log keyed by its content and the settings; ``task`` is one log's work and ``engine`` runs the tasks on
``dask.distributed``, ``extract`` drives both; ``series``, ``report`` and ``figures`` turn the per-log
estimates into each robot's history, onsets and alerts; ``library`` clusters each robot's motion
primitives from all its logs.
"""
