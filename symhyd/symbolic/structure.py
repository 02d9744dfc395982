"""The structural checks of a port-Hamiltonian model: J skew, R symmetric and ⪰ 0, and the
power balance dH/dt = −∇HᵀR∇H + yᵀu + ∇Hᵀdrift on every branch of g.

:meth:`symhyd.symbolic.phmodel.PortHamiltonianModel.check_structure` calls
:func:`check_structure`; what a model does not have is reported (``not_applicable``), not
failed.
"""

from __future__ import annotations

import itertools
import math
import random
from dataclasses import dataclass, field

import sympy as sp

__all__ = ["NOT_APPLICABLE", "StructureReport", "check_structure"]

#: The verdict of a structural check that the model gives nothing to check.
NOT_APPLICABLE = "not applicable"


@dataclass(frozen=True)
class StructureReport:
    """What :meth:`~symhyd.symbolic.phmodel.PortHamiltonianModel.check_structure` found.

    Attributes
    ----------
    J_skew : bool
        J + Jᵀ == 0 identically.
    R_symmetric : bool
    R_psd : True, False or "unknown"
        R ⪰ 0 for every admissible point. "unknown" when sympy cannot sign it; then
        ``evidence`` says what sampling found (a negative sample makes it False).
    power_balance : True, False or "not applicable"
        dH/dt == −∇HᵀR∇H + yᵀu + ∇Hᵀdrift identically, on every branch of g.
        ``"not applicable"`` when H has no gradient (a model that is all drift): the
        identity would read 0 = 0.
    evidence : str
        How R_psd was decided (symbolic minors, or the samples and the smallest eigenvalue).
    details : dict
        Residuals behind each verdict (sympy expressions), keyed by description.
    not_applicable : dict
        The checks or structure the model does not have, each with the reason (a model
        without inputs has no port; a constant H makes J, R and the power balance void).
    """

    J_skew: bool
    R_symmetric: bool
    R_psd: bool | str
    power_balance: bool | str
    evidence: str = ""
    details: dict = field(default_factory=dict, compare=False)
    not_applicable: dict = field(default_factory=dict, compare=False)

    @property
    def ok(self) -> bool:
        """Every check that applies passes: J skew, R symmetric and ⪰ 0 (proved), and the
        power balance (True, or "not applicable": see :attr:`not_applicable`)."""
        return (
            self.J_skew
            and self.R_symmetric
            and self.R_psd is True
            and self.power_balance in (True, NOT_APPLICABLE)
        )

    def as_dict(self) -> dict:
        return {
            "J_skew_symmetric": self.J_skew,
            "R_symmetric": self.R_symmetric,
            "R_positive_semidefinite": self.R_psd,
            "power_balance": self.power_balance,
            "evidence": self.evidence,
            "not_applicable": dict(self.not_applicable),
        }


#: The verdict of a structural check that the model gives nothing to check.
NOT_APPLICABLE = "not applicable"


def check_structure(model, samples: int = 200, seed: int = 0) -> StructureReport:
    """Check J skew, R symmetric and ⪰ 0, and the power balance on every branch.

    What a model does not have is reported, not failed (``not_applicable``): a
    model without inputs has no port; with a constant H (a model that is all drift)
    the power balance is ``"not applicable"``.

    R ⪰ 0 is decided symbolically from the principal minors when sympy can sign
    them; otherwise ``samples`` random points inside Ω (log-uniform positive
    parameters, states drawn around the domain) decide False on a negative
    eigenvalue, and "unknown" otherwise, with the smallest eigenvalue as evidence.
    """
    details: dict = {}
    n = len(model.states)
    J_res = (model.J + model.J.T).applyfunc(sp.simplify)
    details["J + J^T"] = J_res
    R_res = (model.R - model.R.T).applyfunc(sp.simplify)
    details["R - R^T"] = R_res
    J_skew = J_res == sp.zeros(n, n)
    R_sym = R_res == sp.zeros(n, n)
    R_psd, evidence = _psd(model, samples, seed) if R_sym else (False, "R is not symmetric")
    not_applicable = {}
    if not model.inputs:
        not_applicable["port"] = (
            "the model has no inputs: no port output y = g^T grad H, and no y^T u "
            "term in the power balance"
        )
    if all(sp.simplify(e) == 0 for e in model.grad_H):
        why = "H has no gradient (grad H = 0): the model has no Hamiltonian part"
        not_applicable["power balance"] = f"{why}; dH/dt = ... would read 0 = 0"
        not_applicable["J, R"] = f"{why}; J and R act on grad H and do not enter f"
        return StructureReport(
            bool(J_skew), bool(R_sym), R_psd, NOT_APPLICABLE, evidence, details, not_applicable
        )

    pb_ok = True
    for br in model.branches:
        f = model.rhs_on(br)
        y = sp.ImmutableMatrix(model.g_on(br).T * model.grad_H)
        dHdt = (model.grad_H.T * f)[0]
        want = (
            -(model.grad_H.T * model.R * model.grad_H)[0]
            + (y.T * model.u)[0]
            + (model.grad_H.T * model.drift_on(br))[0]
        )
        res = sp.simplify(dHdt - want)
        details[f"power balance residual ({br.label})"] = res
        pb_ok = pb_ok and res == 0
    return StructureReport(
        bool(J_skew), bool(R_sym), R_psd, bool(pb_ok), evidence, details, not_applicable
    )


def _psd(model, samples: int, seed: int):
    R = model.R
    n = R.rows
    minors = []
    for k in range(1, n + 1):
        for idx in itertools.combinations(range(n), k):
            sub = R.extract(list(idx), list(idx))
            if any(e != 0 for e in sub):
                minors.append(sp.simplify(sub.det()))
    if all(mi.is_nonnegative is True for mi in minors):
        return True, "every principal minor of R is nonnegative (symbolic)"
    for mi in minors:
        if mi.is_negative is True:
            return False, f"principal minor {mi} of R is negative (symbolic)"
    return _sampled_psd(model, samples, seed)


def _sampled_psd(model, samples: int, seed: int):
    import numpy as np

    syms = list(model.x) + list(model.theta)
    fR = sp.lambdify(syms, model.R, modules="numpy")
    faces = [sp.lambdify(syms, e, modules="numpy") for _, e in model.domain]
    rng = random.Random(seed)
    worst, worst_at, used = math.inf, None, 0
    for _ in range(20 * samples):
        if used >= samples:
            break
        th = [math.exp(rng.uniform(-1.0, 1.0)) for _ in model.theta]
        xs = [rng.uniform(-2.0, 2.0) for _ in model.x]
        pt = xs + th
        try:
            if any(float(fc(*pt)) < 0 for fc in faces):
                continue
            Rv = np.array(fR(*pt), dtype=float)
        except (TypeError, ValueError, ZeroDivisionError):
            continue
        if not np.all(np.isfinite(Rv)):
            continue
        used += 1
        lam = float(np.linalg.eigvalsh(0.5 * (Rv + Rv.T)).min())
        if lam < worst:
            worst, worst_at = lam, pt
    if used == 0:
        return "unknown", "sympy cannot sign R and no sample point inside the domain was found"
    at = ", ".join(f"{s}={v:.3g}" for s, v in zip(syms, worst_at, strict=True))
    if worst < -1e-12:
        return False, f"R has eigenvalue {worst:.3g} < 0 at {at} (sampled)"
    return "unknown", (
        f"sympy cannot sign R; smallest eigenvalue over {used} samples inside the "
        f"domain is {worst:.3g} (at {at})"
    )
