"""Motion primitives: cutting them from logs, clustering them, and the library file."""
