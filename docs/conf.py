"""Sphinx configuration of the project's documentation (MyST Markdown pages, built by `make docs`)."""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))          # the `analysis` package of this checkout
sys.path.insert(0, str(HERE / "_ext"))        # local extensions (config_keys, ...)

project = "granular-ripples"
author = "The granular-ripples authors"
copyright = "2026, the granular-ripples authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "config_keys",
    "api_modules",
    "machine_paths",  # no absolute path of the building machine in a page (module constants)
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

# docstrings: reStructuredText with ``literal`` markup; NumPy- or Google-style sections where a
# docstring has them (napoleon)
napoleon_google_docstring = True
napoleon_numpy_docstring = True

# furo: responsive (the sidebars fold away on a narrow window); a wide table or code block
# scrolls inside its own box instead of being clipped
html_theme = "furo"
html_title = "granular-ripples"
html_static_path = []
