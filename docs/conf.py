"""Sphinx configuration of the exo-verify manual (``sphinx-build -W -b html docs docs/_build/html``)."""

import os
import sys
from pathlib import Path

from exo_verify import __version__

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

project = "exo-verify"
author = "exo-verify contributors"
copyright = "exo-verify contributors, MIT licence"
release = version = __version__   # the package is the one source of the version

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "numpydoc",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "results_tables",
    "import_diagram",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
smartquotes = False
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip",
                    "auto_examples/*.md5", "auto_examples/*.json", "**.codeobj.json"]
suppress_warnings = ["myst.xref_missing", "myst.header"]

numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_member_order = "bysource"

sphinx_gallery_conf = {
    "examples_dirs": str(HERE.parent / "examples" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
}

html_theme = "alabaster"
html_theme_options = {"page_width": "1320px", "sidebar_width": "240px", "code_font_size": "0.8em",
                      "body_max_width": "none"}
html_static_path = []
