"""Sphinx configuration of the afsmc-study documentation (built with warnings as errors).

sphinx-build -W --keep-going -b html docs <output folder>
"""

from __future__ import annotations

import sys
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _installed_version
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

project = "afsmc-study"
author = "the afsmc-study authors"
copyright = "2026, the afsmc-study authors"
try:
    release = _installed_version("afsmc-study")
except PackageNotFoundError:  # building from a checkout that is not installed
    release = "unknown"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax served from _static/mathjax: the maths renders offline
    "numpydoc",
    "myst_parser",
    "afsmc_docs",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "generated/*.md"]
templates_path: list[str] = []

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# MathJax 3 from the sphinx-mathjax-offline package (the docs extra), copied into the build:
# no page loads a script from a CDN (tests/test_docs.py checks the built HTML)
mathjax_path = "mathjax/tex-chtml.js"
myst_heading_anchors = 3

autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # numpydoc shows the types from the docstrings
autodoc_default_options = {"members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
version = release
html_title = f"afsmc-study {release}"
html_static_path: list[str] = []
