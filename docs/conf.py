"""Sphinx configuration of pcontrol's documentation.

Build (warnings and broken cross-references are errors)::

    pip install -e ".[docs]"
    sphinx-build -W -n -b html docs docs/_build/html

The build makes no network access: the intersphinx inventories of Python, numpy, scipy,
Pinocchio, qpsolvers, lxml and matplotlib are files of this repository
(``docs/_inventories/*.inv``, written by ``docs/_inventories/generate.py`` from the
installed packages' public names and the projects' URL patterns), because CI and the
development machines reach only package registries. The API reference (``docs/api/``)
is generated at each build from ``pcontrol.__all__`` and the package's modules
(``docs/_ext/pcontrol_api.py``); the tutorials are the scripts of ``docs/tutorials/``,
executed by sphinx-gallery (``PCONTROL_DOCS_SKIP_TUTORIALS=1`` skips running them).
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
# sphinx-autodoc-typehints calls an API that Sphinx 9 deprecates, once per docstring: not a
# problem of these documents (Python warnings, not Sphinx warnings), only noise in the log
warnings.filterwarnings("ignore", message=".*set_application.*")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))

import pcontrol  # noqa: E402

project = "pcontrol"
author = "pcontrol developers"
copyright = "pcontrol developers"
release = pcontrol.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax served from _static: the pages' maths render offline
    "sphinx.ext.viewcode",
    "sphinx_autodoc_typehints",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "pcontrol_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "figures", "_inventories", "tutorials/*.rst", "**.ipynb"]
templates_path: list[str] = []

# -- HTML ------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"pcontrol {release}"
html_static_path: list[str] = []
html_show_sourcelink = False

# -- Markdown (MyST): docs/formulation.md's $...$ and $$...$$ ---------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_dmath_double_inline = True
myst_heading_anchors = 3

# -- autodoc, napoleon (Google docstrings), type hints --------------------------------
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_class_signature = "mixed"
autodoc_inherit_docstrings = True
autosummary_generate = False  # docs/_ext/pcontrol_docs.py writes the pages itself
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = True
typehints_use_signature = False
typehints_document_rtype = True
always_document_param_types = False
typehints_defaults = None

# -- intersphinx: stored inventories, never downloaded ---------------------------------
_INV = HERE / "_inventories"
intersphinx_mapping = {
    "python": ("https://docs.python.org/3/", str(_INV / "python.inv")),
    "numpy": ("https://numpy.org/doc/stable/", str(_INV / "numpy.inv")),
    "scipy": ("https://docs.scipy.org/doc/scipy/", str(_INV / "scipy.inv")),
    "pinocchio": (
        "https://gepettoweb.laas.fr/doc/stack-of-tasks/pinocchio/master/doxygen-html/",
        str(_INV / "pinocchio.inv"),
    ),
    "qpsolvers": ("https://qpsolvers.github.io/qpsolvers/", str(_INV / "qpsolvers.inv")),
    "lxml": ("https://lxml.de/apidoc/", str(_INV / "lxml.inv")),
    "matplotlib": ("https://matplotlib.org/stable/api/", str(_INV / "matplotlib.inv")),
}
intersphinx_timeout = 1
intersphinx_disabled_reftypes = ["std:doc"]

# -- sphinx-gallery: the tutorials -------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["tutorials"],
    "gallery_dirs": ["auto_tutorials"],
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "plot_gallery": "False" if os.environ.get("PCONTROL_DOCS_SKIP_TUTORIALS") else "True",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "capture_repr": (),
}

nitpicky = True
# The compiled kernels' state structs derive from numba's StructRefProxy; numba's own
# inventory is not among the offline ones (docs/_inventories), so the base is plain text.
nitpick_ignore = [("py:class", "numba.experimental.structref.StructRefProxy")]
