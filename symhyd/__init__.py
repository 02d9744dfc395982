"""symhyd: symbolic modeling, structure-preserving scaling and code generation for
port-Hamiltonian models; the paper's hydraulic cylinder ships as the library model "cylinder".

The front door::

    import symhyd as sh
    model = sh.PortHamiltonianModel(name=..., states=..., inputs=..., parameters=...,
                                    H=..., J=..., R=..., g=..., domain=...)
    sc = sh.derive_scaling(model, unity=[...]);  sc.check()
    sh.minimum_group_count(model);  sh.simulate(model, theta, x0, sh.sine(a, f), t)
    sh.generate_code(model, directory);  sh.models.get("cylinder")

Every function takes the model first; ``None`` (or a registered name) means a library
model, the paper's cylinder by default. Heavy layers (sympy, casadi) are imported on
first use, so ``import symhyd`` stays fast and imports no casadi.
"""

from __future__ import annotations

from symhyd._version import __version__
from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.parameters import FIGURE2_THETA, Theta, theta_special

__all__ = [
    "Experiment",
    "FIGURE2_THETA",
    "ParameterError",
    "PortHamiltonianModel",
    "Simulator",
    "Theta",
    "Variable",
    "__version__",
    "check_structure_preservation",
    "derive_scaling",
    "enumerate_unity_sets",
    "generate_code",
    "invariant_groups",
    "minimum_group_count",
    "models",
    "run_point",
    "simulate",
    "sine",
    "theta_special",
]


def _model(model):
    from symhyd.models import resolve

    return resolve(model)


def derive_scaling(model, unity, **kwargs):
    """:func:`symhyd.symbolic.scaling.derive_scaling` (``model`` may be a library name)."""
    from symhyd.symbolic.scaling import derive_scaling as derive

    return derive(_model(model), unity, **kwargs)


def check_structure_preservation(model, T, X, U, labels=None):
    """:func:`symhyd.symbolic.scaling.check_structure_preservation` (model may be a name)."""
    from symhyd.symbolic.scaling import check_structure_preservation as check

    return check(_model(model), T, X, U, labels)


def minimum_group_count(model=None):
    """:func:`symhyd.symbolic.groups.minimum_group_count` (default: the cylinder)."""
    from symhyd.symbolic.groups import minimum_group_count as count

    return count(_model(model))


def enumerate_unity_sets(model=None, size=None):
    """:func:`symhyd.symbolic.groups.enumerate_unity_sets` (default: the cylinder)."""
    from symhyd.symbolic.groups import enumerate_unity_sets as enumerate_sets

    return enumerate_sets(_model(model), size)


def invariant_groups(model=None):
    """:func:`symhyd.symbolic.groups.invariant_groups` (default: the cylinder)."""
    from symhyd.symbolic.groups import invariant_groups as invariants

    return invariants(_model(model))


def simulate(model, theta, x0, u, t_grid, **kwargs):
    """:func:`symhyd.numeric.simulation.simulate` (``model`` may be a library name)."""
    from symhyd.numeric.simulation import simulate as run

    return run(_model(model), theta, x0, u, t_grid, **kwargs)


def __getattr__(name):
    # Lazy attributes: each branch is a plain import, so the dependency stays visible.
    if name == "PortHamiltonianModel":
        from symhyd.symbolic.phmodel import PortHamiltonianModel as value
    elif name == "Variable":
        from symhyd.symbolic.phmodel import Variable as value
    elif name == "models":
        import symhyd.models as value
    elif name == "sine":
        from symhyd.numeric.signals import sine as value
    elif name == "generate_code":
        from symhyd.codegen import generate_code as value
    elif name == "run_point":
        from symhyd.experiment.point import run_point as value
    elif name == "Simulator":
        from symhyd.numeric.simulator import Simulator as value
    elif name == "Experiment":
        from symhyd.experiment.prepared import Experiment as value
    else:
        raise AttributeError(f"module 'symhyd' has no attribute {name!r}")
    globals()[name] = value
    return value
