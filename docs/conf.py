"""Sphinx configuration of the project's documentation (MyST Markdown pages, built by `make docs`)."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))          # the `analysis` package of this checkout
sys.path.insert(0, str(HERE / "_ext"))        # local extensions (config_keys)

project = "granular-ripples"
author = "The granular-ripples authors"
copyright = "2026, the granular-ripples authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "config_keys",
    "api_modules",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3
suppress_warnings = []

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}
autodoc_typehints = "none"
autodoc_mock_imports = ["lammps", "mpi4py"]

html_theme = "alabaster"
html_title = "granular-ripples"
html_theme_options = {"fixed_sidebar": True, "page_width": "1100px", "sidebar_width": "240px"}
html_static_path = []
