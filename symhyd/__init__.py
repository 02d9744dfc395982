"""symhyd: the nominal hydraulic cylinder, symbolically, with structure-preserving scaling.

The symbolic layer (:mod:`symhyd.models.hydraulic_cylinder.model`, :mod:`symhyd.symbolic.scaling`,
:mod:`symhyd.symbolic.linearization`) imports no casadi. The numeric layer is imported on demand.
"""

from symhyd.models.hydraulic_cylinder.parameters import (
    FIGURE2_THETA,
    ParameterError,
    Theta,
    theta_special,
)

__version__ = "0.1.0"

__all__ = ["FIGURE2_THETA", "ParameterError", "Theta", "theta_special", "__version__"]
