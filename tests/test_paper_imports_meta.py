"""Meta-test: the generic layers do not import the paper's package.

The paper's own experiment, figures and design live in ``symhyd/paper/``; the layers that
serve any model (design's map tools, identification, numeric, experiment, symbolic,
codegen) run a model's experiment from its card (:mod:`symhyd.experiment.generic`) and
must not reach into ``symhyd.paper``. Read from the source (AST): imports inside
functions count, and so do ``from symhyd import paper``, relative imports that resolve
into the package and ``importlib.import_module("symhyd.paper...")``.

``EXCEPTIONS`` is exact: a listed module that no longer imports the paper must leave the
list (the test fails until it does), and a new one may not be added, so it can only shrink.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "symhyd"

#: The generic layers checked (folders under symhyd/).
GENERIC_TREES = ("design", "identification", "numeric", "experiment", "symbolic", "codegen")

#: Modules that still import symhyd.paper, and why. Only shrinks.
EXCEPTIONS = {
    "design/map_model.py": (
        "the library variants' singular limit tau* = 0 (the variant without its servo "
        "valve, symhyd.paper.experiment.variants.variant_reduce) is not on their cards yet; "
        "the points themselves run the card's experiment"
    ),
}

PAPER = "symhyd.paper"


def _is_paper(module: str) -> bool:
    return module == PAPER or module.startswith(PAPER + ".")


def _absolute(rel: str, node: ast.ImportFrom) -> str:
    """The absolute module of a relative ``from ... import`` in the module at ``rel``."""
    package = ["symhyd", *rel.split("/")[:-1]]  # a package's __init__ is in its folder too
    base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
    return ".".join([*base, *([node.module] if node.module else [])])


def paper_imports(rel: str, source: str) -> list[str]:
    """Lines of ``source`` (the module at ``rel`` under symhyd/) that import symhyd.paper."""
    out = []
    for node in ast.walk(ast.parse(source)):
        mods: list[str] = []
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = _absolute(rel, node) if node.level else (node.module or "")
            mods = [mod, *(f"{mod}.{a.name}" for a in node.names)]
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "attr", getattr(node.func, "id", None))
            in ("import_module", "__import__")
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            mods = [node.args[0].value]
        if any(_is_paper(m) for m in mods):
            out.append(f"line {node.lineno}: {next(m for m in mods if _is_paper(m))}")
    return out


def _generic_modules():
    for tree in GENERIC_TREES:
        for path in sorted((ROOT / tree).rglob("*.py")):
            yield path.relative_to(ROOT).as_posix(), path


def test_the_detector_sees_every_form_of_import():
    # Independent cases written here: each form imports the paper, the last ones do not.
    cases = {
        "import symhyd.paper.experiment.point": True,
        "from symhyd.paper.experiment.point import run_point": True,
        "from symhyd import paper": True,
        "def f():\n    from symhyd.paper import run_point\n": True,
        "from ..paper.experiment import variants": True,  # from symhyd/design/x.py
        "from .. import paper": True,
        "import importlib\nimportlib.import_module('symhyd.paper.experiment')": True,
        "from symhyd.experiment.generic import run_generic_point": False,
        "from . import map_model": False,
        "x = 'symhyd.paper'": False,
        "import symhyd.papers_of_others": False,
    }
    for src, expected in cases.items():
        assert bool(paper_imports("design/x.py", src)) is expected, src


def test_generic_layers_do_not_import_the_paper():
    found = {}
    for rel, path in _generic_modules():
        hits = paper_imports(rel, path.read_text())
        if hits:
            found[rel] = hits
    new = {k: v for k, v in found.items() if k not in EXCEPTIONS}
    assert not new, (
        "generic modules import symhyd.paper (run the model's card experiment, "
        f"symhyd.experiment.generic, instead): {new}"
    )
    stale = sorted(set(EXCEPTIONS) - set(found))
    assert not stale, f"no longer import symhyd.paper: remove them from EXCEPTIONS: {stale}"
    assert all(reason.strip() for reason in EXCEPTIONS.values())
