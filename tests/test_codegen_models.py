"""Code generation for any model, and one documented behaviour of both backends (issue 9, 13.8).

References are independent of the generator: the user model's equations typed by hand
(tests/test_user_model_numeric.py), the square-root guard's closed form, the cylinder's
Jacobian structure read off equations (1), and its DC force gain worked out by hand.
"""

from __future__ import annotations

import importlib.util
import math
import re

import casadi as ca
import numpy as np
import pytest
from test_user_model_numeric import SPRING, THETA, typed_spring_rhs

from symhyd.codegen import default_generated_dir, generate_code
from symhyd.codegen.build import build_library
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA

GEN = default_generated_dir()


def _load(path):
    spec = importlib.util.spec_from_file_location(path.stem + "_under_test", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def spring_code(tmp_path_factory):
    d = tmp_path_factory.mktemp("spring")
    generate_code(SPRING, d)
    return d


@pytest.fixture(scope="module")
def cyl():
    lib = build_library(GEN)
    names = ("rhs", "rhs_guarded", "tf_gain")
    return _load(GEN / "hydcyl_numpy.py"), {n: ca.external(f"hydcyl_{n}", str(lib)) for n in names}


def test_generate_code_writes_c_and_numpy_for_a_user_model(spring_code):
    names = sorted(p.name for p in spring_code.iterdir())
    assert "cylinder_with_spring.c" in names and "cylinder_with_spring.h" in names
    mod = _load(spring_code / "cylinder_with_spring_numpy.py")
    assert mod.THETA_NAMES == SPRING.parameter_names
    th = [THETA[n] for n in SPRING.parameter_names]
    lib = build_library(spring_code, prefix="cylinder_with_spring")
    c_rhs = ca.external("cylinder_with_spring_rhs", str(lib))
    rng = np.random.default_rng(4)
    for uu in (2e-5, -3e-5, 0.0):
        x = np.array([0.01, rng.uniform(-2, 2), 3.1e6, 4.2e6])
        ref = typed_spring_rhs(x, uu, THETA)
        tol = {"rtol": 1e-11, "atol": 1e-9 * np.abs(ref).max()}
        np.testing.assert_allclose(mod.rhs(x, uu, th), ref, **tol)
        np.testing.assert_allclose(mod.rhs_guarded(x, uu, th), ref, **tol)
        np.testing.assert_allclose(np.array(c_rhs(x, uu, th)).ravel(), ref, **tol)
    # The spring enters the linearization: dp_m/dt gains -K s, so A[1, 0] = -K.
    assert mod.linearized_A(th)[1, 0] == pytest.approx(-THETA["K"], rel=1e-14)


def test_outside_omega_exact_is_nan_and_guarded_is_the_floor_in_both_backends(cyl):
    # Issue 13.8: x = (0, 0, 7.1e6, 3e6), u = 1e-3, Figure 2's θ: p+ > P, so the valve's
    # sqrt(P - p+) has a negative radicand. Exact: NaN in dp+/dt in numpy AND C.
    # Guarded: the radicand floored at 1e-300, dp+/dt = b C sqrt(1e-300) u / V+ (V+ at s = 0).
    hn, c = cyl
    M, D, L, Ap, Am, b, C, P = FIGURE2_THETA
    x, uu = [0.0, 0.0, 7.1e6, 3e6], 1e-3
    exact_np = hn.rhs(x, uu, FIGURE2_THETA)
    exact_c = np.array(c["rhs"](x, uu, FIGURE2_THETA)).ravel()
    assert np.isnan(exact_np[2]) and np.isnan(exact_c[2])
    floor = b * C * math.sqrt(1e-300) * uu / (Ap * L / 2)
    for g in (
        hn.rhs_guarded(x, uu, FIGURE2_THETA),
        np.array(c["rhs_guarded"](x, uu, FIGURE2_THETA)).ravel(),
    ):
        assert g[2] == pytest.approx(floor, rel=1e-12)
        np.testing.assert_allclose(g[[0, 1, 3]], exact_np[[0, 1, 3]], rtol=1e-14)
        np.testing.assert_allclose(g[[0, 1, 3]], exact_c[[0, 1, 3]], rtol=1e-14)


def test_both_headers_state_the_exact_and_guarded_behaviour():
    h = (GEN / "hydcyl.h").read_text()
    py = (GEN / "hydcyl_numpy.py").read_text()
    for text in (h, py):
        assert "rhs_guarded" in text and "NaN outside Omega" in text


def test_c_header_has_a_guard_layout_and_the_jacobian_sparsity():
    h = (GEN / "hydcyl.h").read_text()
    assert re.search(r"#ifndef HYDCYL_H\s*\n#define HYDCYL_H", h)
    assert h.rstrip().endswith("#endif /* HYDCYL_H */")
    assert "arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2]" in h
    assert "arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])" in h
    # Structure of d(dx/dt)/dx read off equations (1): ds/dt = p_m/M depends on p_m only;
    # dp_m/dt on p_m, p+, p-; dp±/dt on s (volume), p_m (v) and its own pressure (valve).
    want = {(0, 1), (1, 1), (1, 2), (1, 3), (2, 0), (2, 1), (2, 2), (3, 0), (3, 1), (3, 3)}
    m = re.search(r"hydcyl_rhs_jacobian:.*?sparsity: (\d+) structurally.*?\n \*\s+(.*?)\n", h, re.S)
    got = {tuple(map(int, pair)) for pair in re.findall(r"\((\d+),(\d+)\)", m.group(2))}
    assert int(m.group(1)) == len(want) and got == want


def test_tf_gain_at_zero_frequency_is_the_documented_limit(cyl):
    # At DC a constant spool opening drives the piston at constant speed: s, p+ and p-
    # grow without bound (gain inf). The force settles: steady momentum needs f = D v, and
    # steady f needs (A+ + A-) 2 b v / L = (A+ B3 - A- B4) u = 2 sqrt(2) C sqrt(P) b u / L,
    # so |G_f(0)| = sqrt(2) C D sqrt(P) / (A+ + A-).
    hn, c = cyl
    M, D, L, Ap, Am, b, C, P = FIGURE2_THETA
    f_dc = math.sqrt(2) * C * D * math.sqrt(P) / (Ap + Am)
    for g in (hn.tf_gain(FIGURE2_THETA, 0.0), np.array(c["tf_gain"](FIGURE2_THETA, 0.0)).ravel()):
        assert not np.any(np.isnan(g))
        assert np.isinf(g[[0, 1, 3]]).all()
        assert g[2] == pytest.approx(f_dc, rel=1e-12)
    # ... and it is the limit: a tiny omega gives nearly the same force gain.
    assert hn.tf_gain(FIGURE2_THETA, 1e-6)[2] == pytest.approx(f_dc, rel=1e-6)
    both = hn.tf_gain(FIGURE2_THETA, np.array([0.0, 10.0]))
    assert both.shape == (4, 2) and np.isinf(both[0, 0]) and np.isfinite(both[:, 1]).all()


def test_codegen_command_for_a_registered_model(tmp_path, capsys):
    from symhyd.cli import main

    out = tmp_path / "spring"
    assert main(["codegen", "--model", "cylinder-spring-load", "--out", str(out)]) == 0
    assert (out / "cylinder_spring_load_numpy.py").is_file()
    assert main(["codegen", "--model", "cylinder-spring-load", "--check", "--out", str(out)]) == 0
    # Bad output folders: one line naming --out, exit code 2.
    capsys.readouterr()
    assert main(["codegen", "--model", "cylinder-spring-load"]) == 2
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert main(["codegen", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("--out" in line for line in err)
