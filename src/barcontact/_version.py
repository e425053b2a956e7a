"""The package version, in a module of its own so that nothing inside the package needs
to import the package root for it.

It is the one place the version is written: ``pyproject.toml`` reads it from here
(``[tool.setuptools.dynamic]``).  A literal, not ``importlib.metadata.version``, because
that lookup costs about 30 ms at every start of the command (docs/performance.md,
"Start-up time").
"""

__version__ = "0.1.0"
