"""Sphinx configuration of the contactopt documentation.

Build (from the repository root; warnings are errors, as in CI)::

    python -m pip install -e ".[docs]"
    python -m sphinx -W --keep-going -b html docs docs/_build/html

The user guide is the Markdown pages of this folder (myst-parser), the API reference is generated from
the numpydoc docstrings (autosummary, :doc:`api`), and the gallery is ``examples/`` (sphinx-gallery).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # document this checkout, not an installed copy
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import contactopt  # noqa: E402

project = "contactopt"
author = "contactopt developers"
copyright = "contactopt developers"
release = version = contactopt.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "**/*.ipynb", "**.md5", "**.py", "**.zip", "auto_examples/*.json"]
html_theme = "alabaster"
html_theme_options = {"description": "contact forces in granular packings", "page_width": "1200px",
                      "sidebar_width": "260px", "fixed_sidebar": True}
html_title = f"contactopt {release}"
# unresolved cross-references (numpy types in docstrings, ``ndarray`` and the like) are not errors
nitpicky = False

# --------------------------------------------------------------------------- Markdown (the user guide)
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
# no raw HTML in the pages: `<N>` (the mean normal force) is text, not a tag
myst_disable_syntax = ["html_inline", "html_block"]
myst_dmath_double_inline = True

# --------------------------------------------------------------------------- API reference
autosummary_generate = True
autosummary_ignore_module_all = False  # a module's public names are its __all__
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
autodoc_inherit_docstrings = False
numpydoc_show_class_members = False  # methods are documented by autodoc's :members:, not a second table
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_validation_checks: set[str] = set()
# a subpackage's page links the names it shares with the front door to their contactopt.* pages
# instead of documenting them twice (_templates/autosummary/module.rst)
autosummary_context = {"front_door": sorted(contactopt.__all__)}

# --------------------------------------------------------------------------- gallery
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    # Executed: every example except the paper's figures. examples/fig*.py reproduce a figure of the
    # paper through `contactopt reproduce` and take minutes each even at their small size, which would
    # put the docs build (CI, 2 cores) far beyond a few minutes; they are in the gallery as source
    # pages, not run. The pattern is searched in the full path: a basename not starting with "fig".
    "filename_pattern": r"[\\/](?!fig)[^\\/]+\.py$",
    # Not in the gallery: pytest files (examples/test_*.py show how to test a solver with contactopt.testing;
    # run as scripts they only define tests, and docs/testing.md presents them).
    "ignore_pattern": r"__init__\.py|(^|[\\/])test_[^\\/]*\.py$",
    # scripts with --out write under _build, and their page shows the figures they saved
    # (docs/_ext/contactopt_gallery.py)
    "reset_argv": "contactopt_gallery.example_argv",
    "within_subsection_order": "contactopt_gallery.TasksThenFigures",
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "write_computation_times": False,  # the build log prints them; no pages that go stale
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "capture_repr": (),
    "matplotlib_animations": False,
    "image_scrapers": ("contactopt_gallery.saved_figures",),
}


# --------------------------------------------------------------------------- consistency checks
def _check_api_page(app, config) -> None:  # type: ignore[no-untyped-def]
    """Every name of ``contactopt.__all__`` is in api.rst (a new public name must get its entry)."""
    from sphinx.util import logging

    text = (HERE / "api.rst").read_text()
    listed = set(re.findall(r"^\s+contactopt\.(\w+)\s*$", text, flags=re.M))
    missing = [n for n in contactopt.__all__ if n not in listed and n != "library"]
    if missing:
        logging.getLogger(__name__).warning("api.rst does not list contactopt.%s (add it to a group)",
                                            ", contactopt.".join(missing))


def setup(app):  # type: ignore[no-untyped-def]
    app.connect("config-inited", _check_api_page)
