"""Sphinx configuration of pingrasp's API reference, built from the docstrings.

    pip install ".[docs]" && python -m sphinx -b html -W --keep-going docs/api docs/api/_build

``.ci/run`` builds it with warnings as errors, so a docstring that does not render fails CI.
"""

project = "pingrasp"
author = "the pingrasp developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
# Google-style docstrings; attributes as fields of their class (a dataclass's fields are also
# members, and two descriptions of one name are a warning).
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True
autodoc_typehints = "description"
autodoc_member_order = "bysource"
html_theme = "alabaster"
exclude_patterns = ["_build"]
