"""Sphinx configuration of the symhyd documentation site.

Build: ``sphinx-build -W -b html docs docs/_build/html`` (warnings are errors in CI).
Pages are MyST Markdown; the notebooks in ``notebooks/`` are copied into ``docs/notebooks/``
and executed by myst-nb, since they are stored without outputs (``tests/test_notebooks.py``
keeps them so). ``SYMHYD_DOCS_EXECUTE=off`` renders them without outputs, for a quick build.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # document this checkout, not whatever symhyd is installed

import symhyd  # noqa: E402

project = "symhyd"
author = "the symhyd developers"
copyright = "2026, the symhyd developers"
version = release = symhyd.__version__

extensions = [
    "myst_nb",  # MyST Markdown pages and the notebooks (includes myst_parser)
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
]

exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints", "jupyter_execute"]
# .rst first: autosummary writes its stub pages with the first suffix.
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

# --- the notebooks, as pages ---------------------------------------------------------------
_NB_SRC, _NB_DST = ROOT / "notebooks", DOCS / "notebooks"
_NB_DST.mkdir(exist_ok=True)
for _nb in sorted(_NB_SRC.glob("*.ipynb")):
    _target = _NB_DST / _nb.name
    if not _target.exists() or _target.read_bytes() != _nb.read_bytes():
        shutil.copyfile(_nb, _target)

nb_execution_mode = os.environ.get("SYMHYD_DOCS_EXECUTE", "cache")
nb_execution_cache_path = str(DOCS / "_build" / ".jupyter_cache")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])

# --- API reference ---------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()  # checked by tests/test_docstrings.py instead

# --- HTML ----------------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"symhyd {release}"
html_static_path = ["_static"]
html_theme_options = {"description": "port-Hamiltonian models, scaled and generated"}
