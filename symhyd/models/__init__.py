"""Library models, registered by name: ``symhyd.models.get("cylinder")``.

Each entry is a factory returning the model's :class:`~symhyd.models.card.ModelCard` (the
model plus its nominal values, unity set, test state, driven input and FIT outputs; cached
by the model module, so ``get`` returns the same hashable model every time). A model in a
user's file comes in the same way: ``get_card("my_model.py:duffing")`` (:func:`load_model`).
The factories import their module on first use, with a plain ``from ... import`` that
every reader (and import-graph tool) sees: importing ``symhyd.models`` (which every
``symhyd.models.hydraulic_cylinder.parameters`` import does) costs no sympy work.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from symhyd.errors import ParameterError

if TYPE_CHECKING:  # pragma: no cover
    from symhyd.models.card import ModelCard
    from symhyd.symbolic.phmodel import PortHamiltonianModel

__all__ = [
    "DEFAULT",
    "get",
    "get_card",
    "library_card_for",
    "load_model",
    "names",
    "register",
    "resolve",
]

#: The model every command uses when none is named: the paper's cylinder.
DEFAULT = "cylinder"


def _cylinder():
    from symhyd.models.hydraulic_cylinder.card import card

    return card()


# Remark 1's missing physics, each the cylinder + terms (issue 10).
def _internal_leakage():
    from symhyd.models import internal_leakage

    return internal_leakage.card()


def _external_leakage():
    from symhyd.models import external_leakage

    return external_leakage.card()


def _coulomb_friction():
    from symhyd.models import coulomb_friction

    return coulomb_friction.card()


def _servo_valve():
    from symhyd.models import servo_valve

    return servo_valve.card()


def _spring_load():
    from symhyd.models import spring_load

    return spring_load.card()


def _extended():
    from symhyd.models import extended

    return extended.card()


_FACTORIES: dict[str, Callable[[], ModelCard]] = {
    DEFAULT: _cylinder,
    "cylinder-internal-leakage": _internal_leakage,
    "cylinder-external-leakage": _external_leakage,
    "cylinder-coulomb-friction": _coulomb_friction,
    "cylinder-servo-valve": _servo_valve,
    "cylinder-spring-load": _spring_load,
    "cylinder-extended": _extended,
}


def register(name: str, factory: Callable[[], ModelCard | PortHamiltonianModel]) -> None:
    """Add a library model under ``name``, built by ``factory`` on first use.

    Parameters
    ----------
    name : str
        The registry name (``--model NAME`` on the command line).
    factory : callable
        Returns the model's :class:`~symhyd.models.card.ModelCard`, or a bare
        PortHamiltonianModel (which then gets a default card).

    Returns
    -------
    None

    Raises
    ------
    ValueError
        When ``name`` is already registered with another factory.

    Examples
    --------
    >>> from symhyd import models
    >>> models.register("cylinder-again", lambda: models.get_card("cylinder"))
    >>> models.get("cylinder-again") == models.get("cylinder")
    True
    >>> _ = models._FACTORIES.pop("cylinder-again")  # keep the registry as it was
    """
    if name in _FACTORIES and _FACTORIES[name] is not factory:
        raise ValueError(f"model name {name!r} is already registered")
    _FACTORIES[name] = factory


def names() -> tuple[str, ...]:
    """Registered model names, in registration order.

    Returns
    -------
    tuple of str

    Raises
    ------
    None

    Examples
    --------
    >>> from symhyd import models
    >>> models.names()[:2]
    ('cylinder', 'cylinder-internal-leakage')
    """
    return tuple(_FACTORIES)


def load_model(spec: str) -> ModelCard:
    """The card of a model in a user's file (:func:`symhyd.models.card.load_model`).

    Parameters
    ----------
    spec : str
        ``FILE.py:NAME`` (a model, a card, or a function returning either), or ``FILE.py``
        with one model.

    Returns
    -------
    ModelCard

    Raises
    ------
    ParameterError
        A missing file, an error while running it, a missing name, or a value that is not
        a model (one line).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from symhyd import models
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "lib.py"
    >>> _ = path.write_text("from symhyd.models import get; cyl = get('cylinder')")
    >>> models.load_model(f"{path}:cyl").unity_set()
    ('M', 'A+', 'L', 'b', 'C')
    """
    from symhyd.models.card import load_model as load

    return load(spec)


def get_card(name: str | None = DEFAULT) -> ModelCard:
    """The card of a library model, or of ``FILE.py:NAME`` (a model in a user's file).

    Parameters
    ----------
    name : str, optional
        A registered name (``symhyd models``) or ``FILE.py:NAME``; None is :data:`DEFAULT`.

    Returns
    -------
    ModelCard

    Raises
    ------
    ParameterError
        For an unknown name (the message lists the known ones) or a bad file.

    Examples
    --------
    >>> from symhyd import models
    >>> models.get_card("cylinder").nominal_source.startswith("Figure 2")
    True
    """
    from symhyd.models.card import as_card, is_file_spec

    if name is None:
        name = DEFAULT
    if isinstance(name, str) and is_file_spec(name):
        return load_model(name)
    try:
        factory = _FACTORIES[name]
    except (KeyError, TypeError):
        raise ParameterError(
            f"unknown model {name!r}; known models: {list(_FACTORIES)} or FILE.py:NAME"
        ) from None
    return as_card(factory, f"model {name!r}")


def get(name: str = DEFAULT) -> PortHamiltonianModel:
    """The model called ``name``: ``get_card(name).model``.

    Parameters
    ----------
    name : str
        A registered name (``symhyd models``) or ``FILE.py:NAME``.

    Returns
    -------
    PortHamiltonianModel
        The same (hashable) value on every call.

    Raises
    ------
    ParameterError
        For an unknown name (the message lists the known ones) or a bad file.

    Examples
    --------
    >>> from symhyd import models
    >>> models.get("cylinder").parameter_names
    ('M', 'D', 'L', 'A+', 'A-', 'b', 'C', 'P')
    """
    return get_card(name).model


def library_card_for(model: PortHamiltonianModel) -> ModelCard | None:
    """The registered card whose model is ``model`` (equal values), if any.

    Parameters
    ----------
    model : PortHamiltonianModel

    Returns
    -------
    ModelCard or None
        None for a model that is not in the library.

    Raises
    ------
    ParameterError
        When a library factory fails (a broken registration).

    Examples
    --------
    >>> from symhyd import models
    >>> models.library_card_for(models.get("cylinder-spring-load")).name
    'cylinder_spring_load'
    """
    for name in _FACTORIES:
        c = get_card(name)
        if c.model == model:
            return c
    return None


def card_of(model=None) -> ModelCard:
    """The card of a model: a card as is; a library name or ``FILE.py:NAME`` loaded; a
    model's own card (the one it arrived with, or its library entry's), else a default card
    (no nominal values, derived unity set, operating-point initial state, first input, all
    declared outputs).

    Parameters
    ----------
    model : ModelCard, PortHamiltonianModel, str or None
        None is the library's default model.

    Returns
    -------
    ModelCard

    Raises
    ------
    ParameterError
        An unknown name, or a file that does not give a model (one line).

    Examples
    --------
    >>> from symhyd import models
    >>> models.card_of(models.get("cylinder")).unity_set()
    ('M', 'A+', 'L', 'b', 'C')
    """
    from symhyd.models.card import ModelCard, known_card
    from symhyd.symbolic.phmodel import PortHamiltonianModel

    if isinstance(model, ModelCard):
        return model
    if model is None or isinstance(model, str):
        return get_card(model)
    if isinstance(model, PortHamiltonianModel):
        found = known_card(model) or library_card_for(model)
        return found if found is not None else ModelCard(model)
    raise ParameterError(
        f"model must be a PortHamiltonianModel, a ModelCard or a name, got {type(model).__name__}"
    )


def resolve(model: PortHamiltonianModel | ModelCard | str | None = None) -> PortHamiltonianModel:
    """A model value from a model, a card, a registered name or ``FILE.py:NAME``.

    Parameters
    ----------
    model : PortHamiltonianModel, ModelCard, str or None
        None is :data:`DEFAULT`, the paper's cylinder.

    Returns
    -------
    PortHamiltonianModel

    Raises
    ------
    ParameterError
        An unknown name, a bad file, or a value that is not a model.

    Examples
    --------
    >>> from symhyd import models
    >>> models.resolve(None) is models.get("cylinder")
    True
    """
    from symhyd.models.card import ModelCard
    from symhyd.symbolic.phmodel import PortHamiltonianModel

    if model is None:
        return get(DEFAULT)
    if isinstance(model, str):
        return get(model)
    if isinstance(model, ModelCard):
        return model.model
    if not isinstance(model, PortHamiltonianModel):
        raise ParameterError(f"model must be a PortHamiltonianModel or a name, got {model!r}")
    return model
