"""Library models, registered by name: ``symhyd.models.get("cylinder")``.

Each entry is a factory returning a :class:`~symhyd.symbolic.phmodel.PortHamiltonianModel`
(cached by the factory, so ``get`` returns the same hashable value every time). The
registry is plain data with explicit imports: adding a model is one import and one entry.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from symhyd.errors import ParameterError
from symhyd.models.hydraulic_cylinder.model import NAME as CYLINDER
from symhyd.models.hydraulic_cylinder.model import cylinder
from symhyd.symbolic.phmodel import PortHamiltonianModel

__all__ = ["DEFAULT", "get", "names", "register", "resolve"]


def _library(module: str) -> Callable[[], PortHamiltonianModel]:
    """Factory of ``symhyd.models.<module>.model``, imported only when the model is asked for."""

    def factory() -> PortHamiltonianModel:
        return importlib.import_module(f"symhyd.models.{module}").model()

    factory.__qualname__ = f"{module}.model"
    return factory


#: The model every command uses when none is named: the paper's cylinder.
DEFAULT = CYLINDER

_FACTORIES: dict[str, Callable[[], PortHamiltonianModel]] = {
    CYLINDER: cylinder,
    # Remark 1's missing physics, each the cylinder + terms (issue 10); imported on first get.
    "cylinder-internal-leakage": _library("internal_leakage"),
    "cylinder-external-leakage": _library("external_leakage"),
    "cylinder-coulomb-friction": _library("coulomb_friction"),
    "cylinder-servo-valve": _library("servo_valve"),
    "cylinder-spring-load": _library("spring_load"),
    "cylinder-extended": _library("extended"),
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
    except KeyError:
        raise ParameterError(f"unknown model {name!r}; known models: {list(_FACTORIES)}") from None
    return factory()


def resolve(model: PortHamiltonianModel | str | None = None) -> PortHamiltonianModel:
    """A model value from a model, a registered name, or None (the default cylinder)."""
    if model is None:
        return get(DEFAULT)
    if isinstance(model, str):
        return get(model)
    if not isinstance(model, PortHamiltonianModel):
        raise ParameterError(f"model must be a PortHamiltonianModel or a name, got {model!r}")
    return model
