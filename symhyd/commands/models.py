"""``symhyd models``: the library models, their variables, units and one-line descriptions."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass

DESCRIPTION = """\
List the registered library models: the paper's cylinder and the additions of its Remark 1
(internal and external leakage, Coulomb friction, servo valve, load spring, all together).
Each model is a port-Hamiltonian declaration; use its name with --model in derive, point
and sweep. With NAME, show that model only.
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


def model_info(name: str) -> ModelInfo:
    """The summary of the registered model ``name`` (ParameterError if unknown)."""
    from symhyd.models import get

    m = get(name)

    def infos(variables):
        return tuple(VariableInfo(v.name, v.unit, v.description) for v in variables)

    return ModelInfo(name, m.description, infos(m.states), infos(m.inputs), infos(m.parameters))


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
    from symhyd.models import get, names

    if args.name:
        get(args.name)  # an unknown name is one clear line (ParameterError), exit 2
    selected = [args.name] if args.name else list(names())
    infos = [model_info(n) for n in selected]
    if args.json:
        print(json.dumps([asdict(i) for i in infos], indent=2))
        return 0
    for info in infos:
        print(f"{info.name}: {info.description}")
        print("  states: " + ", ".join(f"{v.name} [{v.unit}]" for v in info.states))
        print("  inputs: " + ", ".join(f"{v.name} [{v.unit}]" for v in info.inputs))
        print("  parameters:")
        for v in info.parameters:
            print(f"    {v.name:<4} [{v.unit}]  {v.description}")
    return 0
