# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.1.0).
# Pure-numpy model functions; importable without sympy or casadi.
# Generated from symhyd.models.hydraulic_cylinder.model.nominal_model (right-hand side, state Jacobian, output maps) and
#   symhyd.symbolic.linearization.linearized_model (A, B, C, D and G(j omega)).
# Source-expression sha256: 27d12e38a3ac44685e4e11111acfb26a05ec1bde22f4b2b77ebf3471cde97cf3
# Printed by: sympy 1.14.0 NumPyPrinter (symhyd.codegen.numpy_backend).
# Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
"""The nominal hydraulic cylinder as pure numpy functions (generated).

Functions: rhs, rhs_jacobian, outputs, port_output, linearized_A, linearized_B,
linearized_C, linearized_D, tf_gain.
Arguments: x = (s, p_m, p+, p-), u = spool displacement, theta = (M, D, L, A+, A-,
b, C, P), omega [rad/s]; all SI. Trailing array dimensions broadcast. No input
validation happens here: use symhyd.models.hydraulic_cylinder.parameters.validate_theta upstream.
Piecewise valve branches are numpy.where, which evaluates both branches; warnings
from the branch not taken are silenced.
"""

import numpy

__all__ = [
    'rhs', 'rhs_jacobian', 'outputs', 'port_output', 'linearized_A', 'linearized_B',
    'linearized_C', 'linearized_D', 'tf_gain',
]

SOURCE_HASH = '27d12e38a3ac44685e4e11111acfb26a05ec1bde22f4b2b77ebf3471cde97cf3'
THETA_NAMES = ('M', 'D', 'L', 'A+', 'A-', 'b', 'C', 'P')
STATE_NAMES = ('s', 'p_m', 'p+', 'p-')
OUTPUT_NAMES = ('p+', 'p-', 'f', 's')


def _pack(entries, shape):
    """Broadcast the entries against each other and stack them into ``shape + (...)``."""
    arrays = numpy.broadcast_arrays(*(numpy.asarray(e, dtype=float) for e in entries))
    return numpy.stack(arrays).reshape(tuple(shape) + arrays[0].shape)


def rhs(x, u, theta):
    """Right-hand side dx/dt of the original representation (5) [m/s, N, Pa/s, Pa/s].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    u : array_like, shape (...)
        Spool displacement [m]; its sign picks the valve branch.
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    xdot : numpy.ndarray, shape (4, ...)
        Right-hand side dx/dt of the original representation (5) [m/s, N, Pa/s, Pa/s].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    u = numpy.asarray(u, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = M**(-1.0)
        _c1 = _c0*p_m
        _c2 = (1/2)*L
        _c3 = (_c2 + s)**(-1.0)
        _c4 = _c1*b
        _c5 = numpy.equal(u, 0)
        _c6 = (_c2 - s)**(-1.0)
        return _pack(
            [
                _c1,
                _c0*(A_plus*M*p_plus - A_minus*M*p_minus - D*p_m),
                -_c3*_c4 + _c3*b*u*numpy.where(numpy.greater(u, 0), C*numpy.sqrt(P - p_plus), numpy.where(_c5, 0, C*numpy.sqrt(p_plus)))/A_plus,
                _c4*_c6 - _c6*b*u*numpy.where(numpy.less(u, 0), C*numpy.sqrt(P - p_minus), numpy.where(_c5, 0, C*numpy.sqrt(p_minus)))/A_minus,
            ],
            (4,),
        )


def rhs_jacobian(x, u, theta):
    """State Jacobian d(dx/dt)/dx of the right-hand side [SI units per unit of x].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    u : array_like, shape (...)
        Spool displacement [m]; its sign picks the valve branch.
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    jac_xdot_x : numpy.ndarray, shape (4, 4, ...)
        State Jacobian d(dx/dt)/dx of the right-hand side [SI units per unit of x].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    u = numpy.asarray(u, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = M**(-1.0)
        _c1 = (1/2)*L
        _c2 = _c1 + s
        _c3 = _c2**(-2.0)
        _c4 = _c0*b
        _c5 = _c4*p_m
        _c6 = numpy.sqrt(P - p_plus)
        _c7 = numpy.greater(u, 0)
        _c8 = numpy.equal(u, 0)
        _c9 = numpy.sqrt(p_plus)
        _c10 = b*u
        _c11 = _c10/A_plus
        _c12 = _c2**(-1.0)
        _c13 = (1/2)*C
        _c14 = _c1 - s
        _c15 = _c14**(-2.0)
        _c16 = numpy.sqrt(P - p_minus)
        _c17 = numpy.less(u, 0)
        _c18 = numpy.sqrt(p_minus)
        _c19 = _c10/A_minus
        _c20 = _c14**(-1.0)
        return _pack(
            [
                0,
                _c0,
                0,
                0,
                0,
                -D*_c0,
                A_plus,
                -A_minus,
                -_c11*_c3*numpy.where(_c7, C*_c6, numpy.where(_c8, 0, C*_c9)) + _c3*_c5,
                -_c12*_c4,
                _c11*_c12*numpy.where(_c7, -_c13/_c6, numpy.where(_c8, 0, _c13/_c9)),
                0,
                -_c15*_c19*numpy.where(_c17, C*_c16, numpy.where(_c8, 0, C*_c18)) + _c15*_c5,
                _c20*_c4,
                0,
                -_c19*_c20*numpy.where(_c17, -_c13/_c16, numpy.where(_c8, 0, _c13/_c18)),
            ],
            (4, 4),
        )


def outputs(x, theta):
    """Measured outputs y0 = (p+, p-, f, s) [Pa, Pa, N, m].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    y0 : numpy.ndarray, shape (4, ...)
        Measured outputs y0 = (p+, p-, f, s) [Pa, Pa, N, m].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        return _pack(
            [
                p_plus,
                p_minus,
                A_plus*p_plus - A_minus*p_minus,
                s,
            ],
            (4,),
        )


def port_output(x, u, theta):
    """Power-conjugate output y = g(x, u)^T grad H(x) [W/m].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p+, p-) [m, kg m/s, Pa, Pa].
    u : array_like, shape (...)
        Spool displacement [m]; its sign picks the valve branch.
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    y : numpy.ndarray, shape (...)
        Power-conjugate output y = g(x, u)^T grad H(x) [W/m].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    u = numpy.asarray(u, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = numpy.sqrt(p_minus)
        _c1 = C*b
        _c2 = numpy.sqrt(p_plus)
        return _pack(
            [
                numpy.where(numpy.greater(u, 0), _c1*(_c0 - numpy.sqrt(P - p_plus)), numpy.where(numpy.equal(u, 0), 0, numpy.where(numpy.less(u, 0), _c1*(-_c2 + numpy.sqrt(P - p_minus)), _c1*(_c0 - _c2)))),
            ],
            (),
        )


def linearized_A(theta):
    """State matrix A of the linearized model (12) [SI units].

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    A : numpy.ndarray, shape (4, 4, ...)
        State matrix A of the linearized model (12) [SI units].
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = M**(-1.0)
        _c1 = 2*_c0*b/L
        return _pack(
            [
                0,
                _c0,
                0,
                0,
                0,
                -D*_c0,
                A_plus,
                -A_minus,
                0,
                -_c1,
                0,
                0,
                0,
                _c1,
                0,
                0,
            ],
            (4, 4),
        )


def linearized_B(theta):
    """Input matrix B of the linearized model (12) [per m of spool].

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    B : numpy.ndarray, shape (4, 1, ...)
        Input matrix B of the linearized model (12) [per m of spool].
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = numpy.sqrt(2)*C*numpy.sqrt(P)*b/L
        return _pack(
            [
                0,
                0,
                _c0/A_plus,
                -_c0/A_minus,
            ],
            (4, 1),
        )


def linearized_C(theta):
    """Output matrix C of the linearized model for y0 = (p+, p-, f, s).

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    C : numpy.ndarray, shape (4, 4, ...)
        Output matrix C of the linearized model for y0 = (p+, p-, f, s).
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        return _pack(
            [
                0,
                0,
                1,
                0,
                0,
                0,
                0,
                1,
                0,
                0,
                A_plus,
                -A_minus,
                1,
                0,
                0,
                0,
            ],
            (4, 4),
        )


def linearized_D(theta):
    """Feedthrough D of the linearized model for y0 = (p+, p-, f, s).

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    D : numpy.ndarray, shape (4, 1, ...)
        Feedthrough D of the linearized model for y0 = (p+, p-, f, s).
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        return _pack(
            [
                0,
                0,
                0,
                0,
            ],
            (4, 1),
        )


def tf_gain(theta, omega):
    """Gain |G(j omega)| of each output of y0 per m of spool, omega in rad/s > 0 [Pa/m, Pa/m, N/m, m/m].

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A+, A-, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].
    omega : array_like, shape (...)
        Angular frequency [rad/s], > 0.

    Returns
    -------
    gain : numpy.ndarray, shape (4, ...)
        Gain |G(j omega)| of each output of y0 per m of spool, omega in rad/s > 0 [Pa/m, Pa/m, N/m, m/m].
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    omega = numpy.asarray(omega, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = 2*b
        _c1 = A_plus*_c0
        _c2 = A_minus*_c0
        _c3 = -_c2
        _c4 = L*M*omega**2
        _c5 = 1j*omega
        _c6 = D*L*_c5 + _c1 - _c4
        _c7 = numpy.sqrt(2)*C*numpy.sqrt(P)/(_c2 + _c6)
        _c8 = 1j/omega
        _c9 = _c7*_c8*b/L
        _c10 = _c0*_c7
        return _pack(
            [
                abs(_c9*(-1j*D*L*omega + _c1 + _c3 + _c4))/A_plus,
                abs(_c9*(_c3 + _c6))/A_minus,
                abs(_c10*(D + M*_c5)),
                abs(_c10*_c8),
            ],
            (4,),
        )
