"""symhyd: the nominal hydraulic cylinder, symbolically, with structure-preserving scaling.

The symbolic layer (:mod:`symhyd.model`, :mod:`symhyd.scaling`,
:mod:`symhyd.linearization`) imports no casadi. The numeric layer is imported on demand.
"""

from .parameters import FIGURE2_THETA, ParameterError, Theta, theta_special

__version__ = "0.1.0"

__all__ = ["FIGURE2_THETA", "ParameterError", "Theta", "theta_special", "__version__"]
