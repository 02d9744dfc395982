"""Meta-test: the generic layers know no model by its name.

What the workflow needs about a model travels on its card (:mod:`symhyd.models.card`).
Outside ``symhyd/models/`` and the paper's own code, no module imports
``symhyd.models.hydraulic_cylinder`` or compares a value with a library model's name.
Read from the source (AST), imports inside functions included. There is no allow-list:
every module outside those trees must pass.

Where the paper's code lives: everything that may name the cylinder sits under
``symhyd/paper/`` -- its experiment of Section IV (``paper/experiment/``: the D*A*P*
point, sweep, Table I, the variants), Remark 3's design behind ``symhyd design``
(``paper/design/``), the D*A*P* explorer behind ``symhyd explore`` (``paper/explore/``) and
the derivation ``symhyd derive`` prints without ``--model`` (``paper/derivation.py``) --
or under ``symhyd/report/`` (the paper's figures and report). The generic map tools
(``symhyd/design/``) and the explorer of any model's sweep file (``symhyd/explore/``)
import none of ``paper/design/`` or ``paper/explore/``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "symhyd"

#: Allowed everywhere below these folders (the model library and the paper's package).
ALLOWED_TREES = ("models", "paper", "report")

LIBRARY_NAMES = {"cylinder"}


def _offences(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            if any("hydraulic_cylinder" in n for n in names):
                out.append(f"line {node.lineno}: from {node.module} import ...")
        elif isinstance(node, ast.Import):
            if any("hydraulic_cylinder" in a.name for a in node.names):
                out.append(f"line {node.lineno}: import {node.names[0].name}")
        elif isinstance(node, ast.Compare):
            consts = [
                c.value
                for c in [node.left, *node.comparators]
                if isinstance(c, ast.Constant) and isinstance(c.value, str)
            ]
            for c in [node.left, *node.comparators]:
                if isinstance(c, (ast.Tuple, ast.List, ast.Set)):
                    consts += [
                        e.value
                        for e in c.elts
                        if isinstance(e, ast.Constant) and isinstance(e.value, str)
                    ]
            if LIBRARY_NAMES.intersection(consts):
                out.append(f"line {node.lineno}: compares with a model name")
        elif isinstance(node, ast.Name) and node.id == "is_cylinder":
            out.append(f"line {node.lineno}: is_cylinder")
    return out


def _generic_modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.split("/")[0] in ALLOWED_TREES:
            continue
        yield rel, path


def test_generic_layers_do_not_name_a_model():
    offenders = {rel: o for rel, path in _generic_modules() if (o := _offences(path))}
    assert not offenders, f"modules outside models/ and the paper's code name a model: {offenders}"


def test_the_meta_test_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text(
        "def f(model):\n"
        "    from symhyd.models.hydraulic_cylinder.model import cylinder\n"
        "    return model.name == 'cylinder'\n"
    )
    assert len(_offences(bad)) == 2


def _paper_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        if any(n == "symhyd.paper" or n.startswith("symhyd.paper.") for n in names):
            out.append(f"line {node.lineno}: {names[0]}")
    return out


def test_the_generic_experiment_imports_no_paper_module():
    # symhyd/experiment/ is the experiment over any card's groups; the paper's D*A*P* stack
    # (symhyd/paper/experiment/) may use it, never the other way round.
    offenders = {
        p.name: o for p in sorted((ROOT / "experiment").glob("*.py")) if (o := _paper_imports(p))
    }
    assert not offenders, f"the generic experiment imports the paper's modules: {offenders}"


def test_the_paper_import_check_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from symhyd.paper.experiment import point\n    return point\n")
    assert _paper_imports(bad) == ["line 2: symhyd.paper.experiment"]


#: The paper's packages that the generic design and explore packages must not import.
PAPER_UI = ("symhyd.paper.design", "symhyd.paper.explore")


def _paper_ui_imports(path: Path) -> list[str]:
    return [h for h in _paper_imports(path) if h.split(": ", 1)[1].startswith(PAPER_UI)]


def test_the_generic_map_tools_and_explorer_import_no_paper_design_or_explorer():
    # symhyd/design/ (the map tools of any model) and symhyd/explore/ (any model's explorer)
    # may be used by the paper's design and explorer, never the other way round.
    offenders = {
        f"{folder}/{p.name}": o
        for folder in ("design", "explore")
        for p in sorted((ROOT / folder).glob("*.py"))
        if (o := _paper_ui_imports(p))
    }
    assert not offenders, f"generic design/explore modules import the paper's: {offenders}"


def test_the_paper_ui_import_check_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from symhyd.paper.explore.app import serve\n    return serve\n")
    assert _paper_ui_imports(bad) == ["line 2: symhyd.paper.explore.app"]
