"""Sphinx configuration: the docs pages (Markdown, MyST) and the API reference generated from
the numpydoc docstrings.  Built by ``make docs`` with warnings as errors."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from geardyn._version import __version__  # noqa: E402

project = "geardyn"
author = "the geardyn developers"
copyright = "2026, the geardyn developers"
release = version = __version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
root_doc = "index"
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]
suppress_warnings = ["myst.xref_missing"]

autosummary_generate = True
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
#: every public name documents its parameters, returns and an example
numpydoc_validation_checks = {"PR01", "RT01", "EX01"}
#: the members of the documented classes (properties, attributes, helpers) are described in
#: the class docstrings and the guides
numpydoc_validation_exclude = {r"\.__init__$", r"\.__post_init__$",
                               r"\.(GearModel|SpeedRamp|PiecewiseLinearModel)\.\w+$"}

html_theme = "alabaster"
html_title = f"geardyn {version}"
