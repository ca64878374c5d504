"""The paper's problem files (TOML), shipped with swimopt as ``swimopt.problems``.

This folder stays at the top of the repository, where a reader looks for it; the build
maps it to the package ``swimopt.problems`` (``package-dir`` in pyproject.toml), so that an
installed swimopt finds the files through :mod:`importlib.resources` from any folder.
"""
