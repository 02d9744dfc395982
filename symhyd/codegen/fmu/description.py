"""``modelDescription.xml`` of a symhyd FMU (FMI 2.0), from an :class:`FmuLayout`.

Units: every Real carries a ``unit``; ``<UnitDefinitions>`` declares each with its SI
base-unit exponents (from pint, :func:`symhyd.quantities.fmi_unit`). FMI 2 allows only
integer exponents, so the valve gain's sqrt(m^5/kg) is declared by name only.
"""

from __future__ import annotations

import datetime
import xml.etree.ElementTree as ET

from symhyd import __version__
from symhyd.codegen.fmu.layout import FmuLayout
from symhyd.quantities import fmi_unit

__all__ = ["model_description", "KINDS"]

#: Interface kinds of ``symhyd fmu --kind``.
KINDS: tuple[str, ...] = ("me", "cs", "both")


def _fmt(v: float) -> str:
    return repr(float(v))


def model_description(
    layout: FmuLayout, kind: str = "both", generation_time=None, fmi: int = 2
) -> bytes:
    """The model description XML (UTF-8 bytes).

    Parameters
    ----------
    layout : FmuLayout
    kind : {"me", "cs", "both"}
        Which interfaces the FMU declares.
    generation_time : datetime, optional
        Recorded as ``generationDateAndTime`` (default: now, UTC).
    fmi : {2, 3}
        FMI version of the description.
    """
    if fmi == 3:
        from symhyd.codegen.fmu.description3 import model_description_3

        return model_description_3(layout, kind, generation_time)
    m = layout.model
    ident = layout.model_identifier
    root = ET.Element("fmiModelDescription", _header(layout, 2, generation_time))
    root.set("guid", layout.guid())
    root.set("numberOfEventIndicators", str(len(m.faces)))
    sources = ["fmi2_wrapper.c", "fmu_core.c", "model.c", "integrator.c"]
    common = {"modelIdentifier": ident, "canNotUseMemoryManagementFunctions": "true"}
    interfaces = (
        ("me", "ModelExchange", {}),
        ("cs", "CoSimulation", {"canHandleVariableCommunicationStepSize": "true"}),
    )
    for short, element, extra in interfaces:
        if kind in (short, "both"):
            _sources(ET.SubElement(root, element, {**common, **extra}), sources)
    _unit_definitions(root, layout)
    _default_experiment(root, layout)

    mv = ET.SubElement(root, "ModelVariables")
    index = {}  # (type, vr) -> 1-based index in ModelVariables
    for i, v in enumerate(layout.variables, start=1):
        index[(v.type, v.vr)] = i
        attrs, ta = variable_attributes(v)
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        if v.derivative is not None:
            ta["derivative"] = str(index[("Real", v.derivative)])
        ET.SubElement(sv, v.type, ta)

    ms = ET.SubElement(root, "ModelStructure")
    outs = [v for v in layout.variables if v.causality == "output"]
    eo = ET.SubElement(ms, "Outputs")
    for v in outs:
        ET.SubElement(eo, "Unknown", {"index": str(index[(v.type, v.vr)])})
    ed = ET.SubElement(ms, "Derivatives")
    ders = [v for v in layout.variables if v.derivative is not None]
    for v in ders:
        ET.SubElement(ed, "Unknown", {"index": str(index[(v.type, v.vr)])})
    ei = ET.SubElement(ms, "InitialUnknowns")
    init = sorted(
        (index[(v.type, v.vr)] for v in layout.variables if v in outs or v in ders) if True else []
    )
    for i in init:
        ET.SubElement(ei, "Unknown", {"index": str(i)})
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def variable_attributes(v) -> tuple[dict, dict]:
    """(variable attributes, type attributes) of an :class:`FmuVariable`, in FMI 2.0 and
    3.0 alike (the caller adds ``derivative``, which the two versions number differently).
    """
    attrs = {
        "name": v.name,
        "valueReference": str(v.vr),
        "description": v.description,
        "causality": v.causality,
        "variability": v.variability,
    }
    if v.initial is not None:
        attrs["initial"] = v.initial
    typed = {}
    if v.type == "Real" and v.unit is not None:
        typed["unit"] = fmi_unit(v.unit).name
    if v.nominal is not None:
        typed["nominal"] = _fmt(v.nominal)
    if v.start is not None:
        typed["start"] = _fmt(v.start)
    return attrs, typed


def _unit_definitions(root, layout: FmuLayout) -> None:
    """``<UnitDefinitions>``: each unit used, with its SI base-unit exponents."""
    units = ET.SubElement(root, "UnitDefinitions")
    seen = {}
    for v in layout.variables:
        if v.unit is not None:
            u = fmi_unit(v.unit)
            seen.setdefault(u.name, u)
    for name in sorted(seen):
        u = seen[name]
        ue = ET.SubElement(units, "Unit", {"name": name})
        if u.exponents is not None:
            attrs = {k: str(e) for k, e in u.exponents.items() if e}
            if u.factor != 1.0:
                attrs["factor"] = _fmt(u.factor)
            ET.SubElement(ue, "BaseUnit", attrs)


def _default_experiment(root, layout: FmuLayout) -> None:
    de = ET.SubElement(root, "DefaultExperiment", {"startTime": "0.0", "tolerance": "1e-09"})
    de.set("stopTime", "1000.0" if layout.representation != "original" else "1.0")


def _header(layout: FmuLayout, fmi: int, generation_time) -> dict:
    """Attributes of ``<fmiModelDescription>`` common to FMI 2 and 3."""
    m = layout.model
    when = generation_time or datetime.datetime.now(datetime.UTC)
    return {
        "fmiVersion": f"{fmi}.0",
        "modelName": f"symhyd {m.name} ({layout.representation} representation)",
        "description": (
            f"symhyd {m.name} in port-Hamiltonian form, exported by symhyd; "
            "the faces of Omega are event indicators, leaving Omega terminates"
        ),
        "generationTool": f"symhyd {__version__}",
        "generationDateAndTime": when.strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "flat",
    }


def _sources(parent, files) -> None:
    se = ET.SubElement(parent, "SourceFiles")
    for f in files:
        ET.SubElement(se, "File", {"name": f})
