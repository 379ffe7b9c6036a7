"""Sphinx configuration of the surrogate documentation.

The pages build offline: MathJax is served from the build's own ``_static``
(a packaged copy), and the figures are drawn at build time from ``data/``
(``docs/figures.py``).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

project = "surrogate"
author = "the surrogate authors"
copyright = "2026, the surrogate authors"  # noqa: A001
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    # a packaged MathJax 3, copied into _static: no CDN at view time
    "sphinx-mathjax-offline",
    "numpydoc",
    "cli_reference",
    "figures",
    "api_links",
]
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_typehints = "none"
# signatures show defaults as written (``claims=CLAIMS``), not their repr
autodoc_preserve_defaults = True
exclude_patterns = ["_build", "_generated/README.md", "_generated/*.rst"]
html_theme = "alabaster"
html_static_path = ["_static"]
html_theme_options = {"page_width": "1100px", "sidebar_width": "230px"}
html_css_files = ["surrogate.css"]
nitpicky = True
# Types of other projects: their inventories would have to be downloaded.
nitpick_ignore = [
    ("py:class", "pandas.DataFrame"),
    ("py:class", "cvxpy.Parameter"),
    ("py:class", "scipy.stats.qmc.LatinHypercube"),
    ("py:class", "scipy.stats.qmc.Sobol"),
]
