"""``modelDescription.xml`` of a symhyd FMU for FMI 3.0, from an :class:`FmuLayout`.

Differences from FMI 2.0 that matter here: typed variable elements (``Float64``,
``Int32``, ``Boolean``), value references unique over all types, the independent
variable ``time``, ``derivative`` naming the state's value reference, the event
indicators listed in ``<ModelStructure>`` (the face margins), and the
``instantiationToken`` in place of the GUID.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from symhyd.codegen.fmu.description import (
    _default_experiment,
    _header,
    _unit_definitions,
    variable_attributes,
)
from symhyd.codegen.fmu.layout import FmuLayout

__all__ = ["model_description_3"]

_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def model_description_3(layout: FmuLayout, kind: str = "both", generation_time=None) -> bytes:
    """The FMI 3.0 model description (UTF-8 bytes); see :func:`model_description`."""
    ident = layout.model_identifier
    root = ET.Element("fmiModelDescription", _header(layout, 3, generation_time))
    root.set("instantiationToken", layout.guid())
    if kind in ("me", "both"):
        ET.SubElement(
            root,
            "ModelExchange",
            {"modelIdentifier": ident, "needsCompletedIntegratorStep": "false"},
        )
    if kind in ("cs", "both"):
        ET.SubElement(
            root,
            "CoSimulation",
            {
                "modelIdentifier": ident,
                "canHandleVariableCommunicationStepSize": "true",
                "hasEventMode": "false",
                "providesIntermediateUpdate": "false",
            },
        )
    _unit_definitions(root, layout)
    _default_experiment(root, layout)
    mv = ET.SubElement(root, "ModelVariables")
    for v in layout.variables:
        attrs, typed = variable_attributes(v)
        attrs.update(typed)  # FMI 3: one element per variable
        if v.derivative is not None:
            attrs["derivative"] = str(v.derivative)
        ET.SubElement(mv, _TYPES[v.type], attrs)
    ms = ET.SubElement(root, "ModelStructure")
    outs = [v for v in layout.variables if v.causality == "output"]
    ders = [v for v in layout.variables if v.derivative is not None]
    for v in outs:
        ET.SubElement(ms, "Output", {"valueReference": str(v.vr)})
    for v in ders:
        ET.SubElement(ms, "ContinuousStateDerivative", {"valueReference": str(v.vr)})
    for vr in sorted(v.vr for v in outs + ders):
        ET.SubElement(ms, "InitialUnknown", {"valueReference": str(vr)})
    if kind in ("me", "both"):
        m0 = layout.vr["m"]
        for k in range(len(layout.model.faces)):
            ET.SubElement(ms, "EventIndicator", {"valueReference": str(m0 + k)})
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")
