"""Sphinx configuration of the swimopt documentation.

Build (the README's command): ``sphinx-build -W -n --keep-going -b html docs docs/_build/html``.
The API reference (``docs/api/``) and the problem-file reference
(``docs/guide/_generated/kinds.rst``) are generated here, before Sphinx reads the sources;
the gallery runs the studies in their quick mode (sphinx-gallery, cached by the md5 of each
example); the reproduction table is read from ``runs/reproduce/report.md``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import swimopt_api  # noqa: E402
import swimopt_gallery  # noqa: E402

import swimopt  # noqa: E402

swimopt_api.write_api(HERE / "api")
swimopt_api.write_problem_reference(HERE / "guide" / "_generated" / "kinds.rst")
swimopt_gallery.write_reproduction_table(ROOT, HERE / "guide" / "_generated" / "reproduce.md")
swimopt_gallery.write_examples(ROOT, HERE / "gallery")

project = "swimopt"
author = "swimopt developers"
copyright = "swimopt developers"
release = version = swimopt.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "swimopt_api",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "gallery", "**/_generated/*.md", "results/**"]
root_doc = "index"
# no typographic quotes and dashes: commands such as ``--quick`` in the studies' docstrings
# must read as typed
smartquotes = False
nitpicky = True
# third-party and standard-library names the docstrings mention, which no inventory resolves
# offline (the build has no network, so no intersphinx); swimopt's own references are all
# checked (docs/_ext/swimopt_api.py resolves them by any exported name)
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|scipy|xarray|casadi|cvxpy|distributed|dask|matplotlib|control)\..*"),
    (r"py:.*", r"(os|json|pathlib|abc|collections\.abc)\..*"),
]
suppress_warnings: list[str] = []

# autodoc + numpydoc: types are in the numpydoc sections, not in the signatures (signature
# annotations would need inventories of numpy, xarray and the standard library)
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autodoc_default_options = {"exclude-members": "__init__, __new__"}
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()

myst_enable_extensions = ["colon_fence"]
myst_heading_anchors = 3

sphinx_gallery_conf = swimopt_gallery.gallery_conf(ROOT, HERE)

html_theme = "furo"
html_title = f"swimopt {release}"
html_static_path = ["_static"]
html_css_files = ["swimopt.css"]
html_show_sourcelink = False
