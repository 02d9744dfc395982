"""Meta-tests of the public API's documentation, as python-control's docstrings_test.py.

Every name in ``symhyd.__all__`` and ``symhyd.paper.__all__`` is the public contract:

- it has a page in the API reference (``docs/api/index.md`` lists it for autosummary);
- a function or class has a numpydoc docstring with a Parameters section that documents
  every parameter of its signature (and nothing that is not in it), Returns (functions),
  Raises (every one of them validates its input), and an Examples section with a doctest;
- those doctests run here, in the default suite.

``__all__`` and ``dir()`` agree for both modules, and the front door imports no casadi.
"""

from __future__ import annotations

import dataclasses
import doctest
import inspect
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import symhyd
import symhyd.paper

ROOT = Path(__file__).resolve().parents[1]
API_INDEX = ROOT / "docs" / "api" / "index.md"
MODULES = {"symhyd": symhyd, "symhyd.paper": symhyd.paper}
#: Public names that are plain values: they need an API page, not a docstring of their own.
DATA = {"__version__"}
PUBLIC = [(modname, name) for modname, module in MODULES.items() for name in sorted(module.__all__)]


def _object(modname, name):
    return getattr(MODULES[modname], name)


def _kind(obj) -> str:
    if isinstance(obj, types.ModuleType):
        return "module"
    if inspect.isclass(obj):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def _documented_names(params) -> set[str]:
    """Names of a numpydoc Parameters section (``a, b : float`` documents a and b)."""
    out = set()
    for p in params:
        for part in p.name.split(","):
            out.add(part.strip().lstrip("*"))
    return out


def _signature_names(obj) -> set[str]:
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return set()  # Exception(*args): the message
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        return {f.name for f in dataclasses.fields(obj) if f.init}
    sig = inspect.signature(obj)
    return {n for n in sig.parameters if n not in ("self", "cls")}


def _api_page_entries() -> dict[str, set[str]]:
    """Names listed for autosummary in docs/api/index.md, by ``currentmodule``."""
    entries: dict[str, set[str]] = {}
    module = None
    in_autosummary = False
    for line in API_INDEX.read_text().splitlines():
        m = re.match(r"\.\. currentmodule:: (\S+)", line.strip())
        if m:
            module = m.group(1)
            continue
        if line.strip().startswith(".. autosummary::"):
            in_autosummary = True
            continue
        if in_autosummary:
            stripped = line.strip()
            if not stripped or stripped.startswith(":"):
                continue
            if stripped.startswith("```") or stripped.startswith(".."):
                in_autosummary = False
                continue
            entries.setdefault(module, set()).add(stripped)
    return entries


@pytest.mark.parametrize("modname", sorted(MODULES))
def test_all_and_dir_agree(modname):
    module = MODULES[modname]
    assert sorted(module.__all__) == sorted(dir(module))
    for name in module.__all__:
        assert getattr(module, name) is not None, name


def test_front_door_exports_generic_names_only():
    paper_names = {"Theta", "FIGURE2_THETA", "theta_special", "run_point", "Experiment"}
    assert not paper_names & set(symhyd.__all__)
    assert set(symhyd.paper.__all__) == paper_names
    assert "PortHamiltonianModel" in dir(symhyd)


def test_import_symhyd_imports_no_heavy_layer():
    code = "import sys, symhyd; print(sorted({'casadi', 'sympy'} & set(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("modname, name", PUBLIC)
def test_public_name_has_an_api_page(modname, name):
    if name in DATA and modname == "symhyd":
        assert f"symhyd.{name}" in API_INDEX.read_text() or name in API_INDEX.read_text()
        return
    assert name in _api_page_entries().get(modname, set()), (
        f"{modname}.{name} has no page: list it under `.. currentmodule:: {modname}` "
        f"in {API_INDEX.relative_to(ROOT)}"
    )


def _public_callables():
    out = []
    for modname, name in PUBLIC:
        obj = _object(modname, name)
        if _kind(obj) in ("function", "class"):
            out.append((modname, name))
    return out


@pytest.mark.parametrize("modname, name", _public_callables())
def test_numpydoc_sections(modname, name):
    obj = _object(modname, name)
    kind = _kind(obj)
    doc = ClassDoc(obj, config={"show_class_members": False}) if kind == "class" else None
    doc = doc or FunctionDoc(obj)
    where = f"{modname}.{name}"
    assert doc["Summary"], f"{where}: no summary line"
    is_exception = kind == "class" and issubclass(obj, BaseException)
    if not is_exception:
        documented = _documented_names(doc["Parameters"])
        expected = _signature_names(obj)
        assert expected <= documented, f"{where}: undocumented parameters {expected - documented}"
        assert documented <= expected, (
            f"{where}: documents {documented - expected}, not in the signature"
        )
        assert doc["Raises"], f"{where}: no Raises section"
    if kind == "function":
        assert doc["Returns"], f"{where}: no Returns section"
    examples = "\n".join(doc["Examples"])
    assert ">>>" in examples, f"{where}: no runnable Examples section"


#: The functions of symhyd.models, whose page (api/generated/symhyd.models) lists them.
MODELS_KNOWN_GAPS: set[str] = set()


def _models_functions():
    import symhyd.models as models

    return [n for n in models.__all__ if inspect.isfunction(getattr(models, n))]


@pytest.mark.parametrize("name", _models_functions())
def test_models_page_functions(name):
    import symhyd.models as models

    obj = getattr(models, name)
    doc = FunctionDoc(obj)
    assert doc["Summary"], f"symhyd.models.{name}: no summary line"
    if name in MODELS_KNOWN_GAPS:
        pytest.skip(f"symhyd.models.{name}: docstring not complete yet (MODELS_KNOWN_GAPS)")
    documented = _documented_names(doc["Parameters"])
    assert _signature_names(obj) <= documented, f"symhyd.models.{name}: undocumented parameters"
    assert doc["Returns"] and doc["Raises"], f"symhyd.models.{name}: Returns/Raises missing"
    assert ">>>" in "\n".join(doc["Examples"]), f"symhyd.models.{name}: no Examples"


def _doctests():
    finder = doctest.DocTestFinder(recurse=False)
    out = []
    for modname, name in PUBLIC:
        obj = _object(modname, name)
        if _kind(obj) == "data":
            continue
        for test in finder.find(obj, f"{modname}.{name}", globs={}):
            if test.examples:
                out.append(pytest.param(test, id=f"{modname}.{name}"))
    for modname, module in MODULES.items():
        for test in finder.find(module, modname, globs={}):
            if test.examples:
                out.append(pytest.param(test, id=f"{modname} (module)"))
    return out


@pytest.mark.parametrize("test", _doctests())
def test_doctest(test, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = doctest.DocTestRunner(
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False
    )
    out: list[str] = []
    result = runner.run(test, out=out.append)
    assert result.failed == 0, "".join(out)


def test_meta_test_catches_a_missing_example_and_parameter():
    def bad(model, theta):
        """Do something.

        Parameters
        ----------
        model : PortHamiltonianModel
            The model.

        Returns
        -------
        None
        """

    doc = FunctionDoc(bad)
    assert _signature_names(bad) - _documented_names(doc["Parameters"]) == {"theta"}
    assert ">>>" not in "\n".join(doc["Examples"])
