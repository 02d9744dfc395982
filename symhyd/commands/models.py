"""``symhyd models``: the library models, their variables, units and one-line descriptions."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass

DESCRIPTION = """\
List the registered library models: the paper's cylinder and the additions of its Remark 1
(internal and external leakage, Coulomb friction, servo valve, load spring, all together).
Each model is a port-Hamiltonian declaration with its card (nominal values and their
source, unity set, test initial state, driven input, FIT outputs); use its name with
--model in any command. With NAME (a library name or FILE.py:NAME, a model in your own
file), show that model only.
"""


@dataclass(frozen=True)
class VariableInfo:
    """One state, input or parameter: plain name, SI unit, description."""

    name: str
    unit: str
    description: str


@dataclass(frozen=True)
class ModelInfo:
    """What ``symhyd models`` prints for one model."""

    name: str
    description: str
    states: tuple[VariableInfo, ...]
    inputs: tuple[VariableInfo, ...]
    parameters: tuple[VariableInfo, ...]
    outputs: tuple[VariableInfo, ...] = ()
    faces: tuple[str, ...] = ()
    card: dict | None = None


def model_info(name: str) -> ModelInfo:
    """The summary of the model ``name``: a library name or ``FILE.py:NAME``
    (ParameterError if unknown)."""
    from symhyd.models import get_card

    card = get_card(name)
    m = card.model

    def infos(variables):
        return tuple(VariableInfo(v.name, v.unit, v.description) for v in variables)

    outputs = tuple(VariableInfo(n, unit, "") for n, _, unit in m.outputs)
    return ModelInfo(
        name,
        card.description or m.description,
        infos(m.states),
        infos(m.inputs),
        infos(m.parameters),
        outputs,
        tuple(m.face_names),
        card.as_dict(),
    )


def add_parser(sub) -> None:
    p = sub.add_parser(
        "models",
        help="list the library models with parameters, units and descriptions",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("name", nargs="?", metavar="NAME", help="show only this model")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of text")
    p.set_defaults(func=run)


def run(args) -> int:
    from symhyd.models import get_card, names

    if args.name:
        get_card(args.name)  # an unknown name or bad file is one clear line, exit 2
    selected = [args.name] if args.name else list(names())
    infos = [model_info(n) for n in selected]
    if args.json:
        print(json.dumps([asdict(i) for i in infos], indent=2))
        return 0
    for info in infos:
        print(f"{info.name}: {info.description}")
        print("  states: " + ", ".join(f"{v.name} [{v.unit}]" for v in info.states))
        print("  inputs: " + ", ".join(f"{v.name} [{v.unit}]" for v in info.inputs))
        if info.outputs:
            print("  outputs: " + ", ".join(f"{v.name} [{v.unit}]" for v in info.outputs))
        if info.faces:
            print("  faces of Omega: " + ", ".join(info.faces))
        nominal = info.card["nominal"]
        print("  parameters:" + (f" (nominal: {info.card['nominal_source']})" if nominal else ""))
        for v in info.parameters:
            value = f"= {nominal[v.name]:g}" if v.name in nominal else "(no nominal value)"
            unit = f"[{v.unit}]"
            print(f"    {v.name:<4} {unit:<15} {value:<19} {v.description}".rstrip())
        unity = info.card["unity"]
        print("  unity set: " + (", ".join(unity) if isinstance(unity, list) else "derived"))
        x0 = info.card["initial_state"]
        print("  test state x(0): " + (", ".join(x0) if isinstance(x0, list) else x0))
        print(
            f"  driven input: {info.card['driven_input']} (amplitude {info.card['amplitude']:g}"
            " scaled); FIT over: " + ", ".join(info.card["fit_outputs"])
        )
    return 0
