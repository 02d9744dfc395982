"""Library models, registered by name: ``symhyd.models.get("cylinder")``.

Each entry is a factory returning a :class:`~symhyd.symbolic.phmodel.PortHamiltonianModel`
(cached by the model module, so ``get`` returns the same hashable value every time).
The factories import their module on first use, with a plain ``from ... import`` that
every reader (and import-graph tool) sees: importing ``symhyd.models`` (which every
``symhyd.models.hydraulic_cylinder.parameters`` import does) costs no sympy work.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from symhyd.errors import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    from symhyd.symbolic.phmodel import PortHamiltonianModel

__all__ = ["DEFAULT", "get", "names", "register", "resolve"]

#: The model every command uses when none is named: the paper's cylinder.
DEFAULT = "cylinder"


def _cylinder():
    from symhyd.models.hydraulic_cylinder.model import cylinder

    return cylinder()


# Remark 1's missing physics, each the cylinder + terms (issue 10).
def _internal_leakage():
    from symhyd.models import internal_leakage

    return internal_leakage.model()


def _external_leakage():
    from symhyd.models import external_leakage

    return external_leakage.model()


def _coulomb_friction():
    from symhyd.models import coulomb_friction

    return coulomb_friction.model()


def _servo_valve():
    from symhyd.models import servo_valve

    return servo_valve.model()


def _spring_load():
    from symhyd.models import spring_load

    return spring_load.model()


def _extended():
    from symhyd.models import extended

    return extended.model()


_FACTORIES: dict[str, Callable[[], PortHamiltonianModel]] = {
    DEFAULT: _cylinder,
    "cylinder-internal-leakage": _internal_leakage,
    "cylinder-external-leakage": _external_leakage,
    "cylinder-coulomb-friction": _coulomb_friction,
    "cylinder-servo-valve": _servo_valve,
    "cylinder-spring-load": _spring_load,
    "cylinder-extended": _extended,
}


def register(name: str, factory: Callable[[], PortHamiltonianModel]) -> None:
    """Add a library model under ``name`` (a factory, called on first :func:`get`)."""
    if name in _FACTORIES and _FACTORIES[name] is not factory:
        raise ValueError(f"model name {name!r} is already registered")
    _FACTORIES[name] = factory


def names() -> tuple[str, ...]:
    """Registered model names, in registration order."""
    return tuple(_FACTORIES)


def get(name: str = DEFAULT) -> PortHamiltonianModel:
    """The library model called ``name``.

    Raises
    ------
    ParameterError
        For an unknown name (the message lists the known ones).
    """
    try:
        factory = _FACTORIES[name]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown model {name!r}; known models: {list(_FACTORIES)}") from None
    return factory()


def resolve(model: PortHamiltonianModel | str | None = None) -> PortHamiltonianModel:
    """A model value from a model, a registered name, or None (the default cylinder)."""
    from symhyd.symbolic.phmodel import PortHamiltonianModel

    if model is None:
        return get(DEFAULT)
    if isinstance(model, str):
        return get(model)
    if not isinstance(model, PortHamiltonianModel):
        raise ParameterError(f"model must be a PortHamiltonianModel or a name, got {model!r}")
    return model
