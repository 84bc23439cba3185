"""Sphinx configuration of the gsph documentation.

Build (warnings are errors, as in CI)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html
"""
import gsph

project = "gsph"
author = "The gsph developers"
copyright = "The gsph developers"
release = gsph.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

root_doc = "index"
exclude_patterns = ["_build"]
templates_path = []

# autodoc / autosummary: every object is documented once, by an explicit directive in
# api.rst; autosummary only draws the summary tables (no stub pages are generated).
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autosummary_generate = False

# numpydoc-style docstrings.
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True
napoleon_use_rtype = False

html_theme = "alabaster"
html_static_path = ["_static"]
html_title = f"gsph {release}"
html_theme_options = {
    "description": "Godunov SPH (Inutsuka 2002) with Numba kernels",
    "fixed_sidebar": True,
}


def _drop_builtin_type_docstrings(app, what, name, obj, options, lines):
    """Module constants (``SOLVERS``, ``EXACT_TOL``, ``__version__``) have no docstring of
    their own, and autodoc falls back to the docstring of their type (dict, int, str).
    Drop that text; the constants are described in api.rst instead."""
    type_doc = getattr(type(obj), "__doc__", None)
    if what == "data" and type(obj).__module__ == "builtins" and type_doc \
            and " ".join(" ".join(lines).split()) == " ".join(type_doc.split()):
        lines.clear()


def setup(app):
    app.connect("autodoc-process-docstring", _drop_builtin_type_docstrings, priority=100)
