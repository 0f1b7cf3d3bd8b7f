"""Sphinx configuration of the fenceless manual (``sphinx-build -W --keep-going -b html docs OUT``).

The pages are Markdown (myst-parser); the API reference is generated from the docstrings
(autosummary writes one page per module into ``api/generated/``, autodoc reads the docstrings,
napoleon the Google-style sections). ``tests/test_docs.py`` builds the manual with warnings as
errors.
"""

from __future__ import annotations

import os
from typing import Any

import fenceless

project = "fenceless"
author = "the fenceless authors"
release = version = fenceless.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build"]
templates_path = ["_templates"]

# FENCELESS_DOCS_QUICK=1 builds the pages without the API reference of every module
# (tests/test_docs.py's default build; its slow build is the whole manual): the API page then
# says so instead of generating one page per module.
QUICK = bool(os.environ.get("FENCELESS_DOCS_QUICK"))
autosummary_generate = not QUICK
exclude_patterns += ["api/generated/**"] if QUICK else []

# Markdown headings (levels 1-3) get anchors, so a page links to another's section
# (`compare.md#the-report`); a link to a missing page or section is a warning, so an error.
myst_heading_anchors = 3

# autodoc: the members each module defines (not what it imports: ``ignore-module-all``), in
# source order; napoleon renders ``Attributes:`` as a field list (``:ivar:``) so a dataclass
# field is not described twice.
autodoc_default_options = {
    "members": True,
    "member-order": "bysource",
    "show-inheritance": True,
    "ignore-module-all": True,
}
autodoc_typehints = "description"
autodoc_class_signature = "separated"
autosummary_ignore_module_all = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True

html_theme = "furo"
html_title = f"fenceless {release}"


def _quick_api_page(app: Any, docname: str, source: list[str]) -> None:
    """In the quick build, the API page's module list is left out (no page per module)."""
    if QUICK and docname == "api":
        head = source[0].split("```{eval-rst}")[0]
        source[0] = head + "(Left out of this quick build: build without FENCELESS_DOCS_QUICK.)\n"


def setup(app: Any) -> None:
    app.connect("source-read", _quick_api_page)
