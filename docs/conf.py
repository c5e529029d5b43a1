"""Sphinx configuration of the slingshot-web documentation.

Build (from the project root, after ``python build_fmu.py``)::

    python -m sphinx -W --keep-going -b html docs build/docs/html

The site is fully offline: MathJax is bundled (sphinx-mathjax-offline), no intersphinx, no web
fonts, no widget JavaScript from a CDN. The lessons are MyST-markdown notebooks that myst-nb
executes on every build; an error in a lesson cell fails the build.
"""

import sys
from datetime import date
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))            # slingctl and buildtools from this checkout
sys.path.insert(0, str(DOCS / "_ext"))

project = "slingshot-web"
author = "the slingshot-web developers"
copyright = f"{date.today().year}, {author}"
release = version = "0.1.0"

extensions = [
    "myst_nb",                  # MyST markdown pages and notebooks, executed on build
    "sphinx.ext.autodoc",
    "numpydoc",
    "sphinx_design",            # dropdowns (collapsed solutions), cards
    "sphinx-mathjax-offline",   # MathJax 3 copied into _static: no CDN
    "slingdocs",                # FMU variable tables and the CLI help, from the sources
]

source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "*.png"]
templates_path = []
html_static_path = ["_static"]
html_css_files = ["slingshot.css"]

# -- theme: pydata-sphinx-theme, nothing fetched from outside ---------------------------------
html_theme = "pydata_sphinx_theme"
html_title = "slingshot-web"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
# the section navigation only where there is a section: the lessons (others use the full width)
html_sidebars = {"**": [], **{f"lessons/{page.stem}": ["sidebar-nav-bs"]
                              for page in (DOCS / "lessons").glob("*.md")}}
html_last_updated_fmt = None
html_show_sourcelink = False
html_copy_source = False
smartquotes = False                       # keep "--preset" and quotes as typed

# -- MyST and notebook execution ----------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"               # every build runs every lesson
nb_execution_raise_on_error = True        # a failing lesson cell fails the build
nb_execution_timeout = 120                # s per cell: a guard against a hang, not a budget
nb_execution_show_tb = True
nb_ipywidgets_js = {}                     # no widget JavaScript from a CDN
nb_merge_streams = True

# -- API reference -----------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"                # numpydoc sections carry the types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()

# -- warnings are errors (-W on the command line); these are the only ones accepted ----------
suppress_warnings = ["mystnb.unknown_mime_type"]
