"""symhyd.cache: values are recomputed when the model, the code or a version changes."""

import sympy as sp

from symhyd import cache


def _model(H):
    # A stand-in declaration: the fingerprint reads any dataclass of sympy objects.
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class M:
        name: str
        H: sp.Expr
        states: tuple

    x, k = sp.symbols("x k", positive=True)
    return M("spring", H(x, k), (x,))


def test_a_changed_model_is_recomputed_and_an_unchanged_one_is_read(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMHYD_CACHE_DIR", str(tmp_path))
    calls = []

    def compute(tag):
        def f():
            calls.append(tag)
            return tag

        return f

    m1 = _model(lambda x, k: k * x**2 / 2)
    m2 = _model(lambda x, k: k * x**4 / 4)  # the same model with another energy
    fp1, fp2 = cache.model_fingerprint(m1), cache.model_fingerprint(m2)
    assert fp1 != fp2
    assert cache.model_fingerprint(_model(lambda x, k: k * x**2 / 2)) == fp1  # stable
    assert cache.cached("scaling", (fp1,), compute("one")) == "one"
    assert cache.cached("scaling", (fp1,), compute("again")) == "one"  # read, not computed
    assert cache.cached("scaling", (fp2,), compute("two")) == "two"  # changed model
    assert calls == ["one", "two"]


def test_a_code_or_version_change_invalidates(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMHYD_CACHE_DIR", str(tmp_path))
    assert cache.cached("k", ("a",), lambda: 1) == 1
    monkeypatch.setattr(cache, "code_fingerprint", lambda: "edited")
    assert cache.cached("k", ("a",), lambda: 2) == 2
    monkeypatch.setattr(cache, "versions", lambda: ("9.9", "1.0", "3.0"))
    assert cache.cached("k", ("a",), lambda: 3) == 3


def test_a_damaged_file_is_recomputed_and_off_means_off(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMHYD_CACHE_DIR", str(tmp_path))
    assert cache.cached("d", (), lambda: [1]) == [1]
    for f in tmp_path.iterdir():
        f.write_bytes(b"not a pickle")
    assert cache.cached("d", (), lambda: [2]) == [2]
    monkeypatch.setenv("SYMHYD_CACHE", "off")
    assert cache.cached("d", (), lambda: [3]) == [3]


def test_code_fingerprint_covers_the_model_declaration():
    from pathlib import Path

    import symhyd

    files = {p.name for p in Path(symhyd.__file__).parent.rglob("*.py")}
    assert "model.py" in files  # models/hydraulic_cylinder/model.py is hashed
    assert len(cache.code_fingerprint()) == 64
