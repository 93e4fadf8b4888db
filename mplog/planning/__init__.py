"""Planning with motion primitives: the costmap, the A* search over primitives, the beta penalty grid, the plan."""
