"""FMU export (FMI 2.0 and 3.0, Model Exchange and Co-Simulation) of a symhyd model.

:func:`build_fmu` writes a ``.fmu`` with ``modelDescription.xml`` (SI units and unit
definitions, every parameter under its own name with the card's nominal value as start
value (Figure 2 for the cylinder), states and derivatives, one input per model input (none
for an autonomous model), the faces of Ω as event indicators, the declared outputs), the C
sources (the wrapper template ``fmi2_wrapper.c`` or ``fmi3_wrapper.c`` and the generated
model and integrator code) and a binary compiled for this platform. Co-Simulation carries
symhyd's compiled Rosenbrock integrator and stops cleanly at the escape from Ω. ``symhyd fmu`` is the command line.
"""

from symhyd.codegen.fmu.build import FMI_VERSIONS, FmuBuild, build_fmu
from symhyd.codegen.fmu.description import KINDS
from symhyd.codegen.fmu.layout import REPRESENTATIONS

__all__ = ["FMI_VERSIONS", "FmuBuild", "KINDS", "REPRESENTATIONS", "build_fmu"]
