"""Files in and out: scene files (TOML), links, text bounded before parsing, mesh files read safely.

``scenefile`` reads and writes scenes (with ``scenewriter`` and ``scenelink``), ``textlimits``
bounds TOML and JSON before a parser sees them, ``userfiles`` opens and writes the files a user
names, ``meshfile`` parses mesh files in a child process.  It imports the core only.
"""
