"""How long a test waits on another process (a subprocess, a Dask worker or scheduler) before calling it hung.

Far longer than any of those steps takes on a loaded machine: a test orders its processes with events and
markers it waits for, never with a time, so this bound only ends a real hang."""

HANG = 600.0
