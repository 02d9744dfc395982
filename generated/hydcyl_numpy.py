# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.2.0).
# Pure-numpy model functions; importable without sympy or casadi.
# Generated from the PortHamiltonianModel 'cylinder' (right-hand side, Jacobian, outputs, energy,
#   faces) and symhyd.symbolic.linearization (A, B, C, D and G(j omega), if present).
# Source-expression sha256: c2676ed5442650be9a8f1fd9ada60002baf769500ba63b792e3d360cdd033335
# Printed by: sympy 1.14.0 NumPyPrinter (symhyd.codegen.numpy_backend).
# Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
"""The model 'cylinder' as pure numpy functions (generated).

Functions: rhs, rhs_guarded, rhs_jacobian, rhs_jacobian_guarded, outputs, port_output,
energy, faces, linearized_A, linearized_B, linearized_C, linearized_D, tf_gain.
Arguments: x = State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa]; u = Input (u) [m];
theta = Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa,
sqrt(m^5/kg), Pa]; omega [rad/s]. Trailing array dimensions broadcast.
No input validation happens here (validate theta upstream, e.g. with
PortHamiltonianModel.theta_values).

Exact vs guarded (the C library has the same names and behaviour): rhs and
rhs_jacobian are exact and return NaN outside Omega where a square-root radicand is
negative; rhs_guarded and rhs_jacobian_guarded floor every radicand at SQRT_FLOOR,
finite everywhere and equal to the exact ones inside Omega.
Piecewise branches are numpy.where, which evaluates every branch; warnings from
the branch not taken are silenced.
"""

import numpy

__all__ = [
    'rhs', 'rhs_guarded', 'rhs_jacobian', 'rhs_jacobian_guarded', 'outputs',
    'port_output', 'energy', 'faces', 'linearized_A', 'linearized_B', 'linearized_C',
    'linearized_D', 'tf_gain',
]

SOURCE_HASH = 'c2676ed5442650be9a8f1fd9ada60002baf769500ba63b792e3d360cdd033335'
MODEL_NAME = 'cylinder'
THETA_NAMES = ('M', 'D', 'L', 'A+', 'A-', 'b', 'C', 'P')
STATE_NAMES = ('s', 'p_m', 'p_plus', 'p_minus')
INPUT_NAMES = ('u',)
OUTPUT_NAMES = ('p_plus', 'p_minus', 'f', 's')
FACE_NAMES = ('s_upper', 's_lower', 'p_plus_low', 'p_plus_high', 'p_minus_low', 'p_minus_high')
SQRT_FLOOR = 1e-300


def _pack(entries, shape):
    """Broadcast the entries against each other and stack them into ``shape + (...)``."""
    arrays = numpy.broadcast_arrays(*(numpy.asarray(e, dtype=float) for e in entries))
    return numpy.stack(arrays).reshape(tuple(shape) + arrays[0].shape)


def rhs(x, u, theta):
    """Right-hand side dx/dt, exact: NaN outside Omega where a square-root radicand is negative [m, kg*m/s, Pa, Pa per s].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    u : array_like, shape (...)
        Input (u) [m].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    xdot : numpy.ndarray, shape (4, ...)
        Right-hand side dx/dt, exact: NaN outside Omega where a square-root radicand is negative [m, kg*m/s, Pa, Pa per s].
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


def rhs_guarded(x, u, theta):
    """Right-hand side dx/dt, square roots guarded (radicand floored at 1e-300): finite everywhere [m, kg*m/s, Pa, Pa per s].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    u : array_like, shape (...)
        Input (u) [m].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    xdot : numpy.ndarray, shape (4, ...)
        Right-hand side dx/dt, square roots guarded (radicand floored at 1e-300): finite everywhere [m, kg*m/s, Pa, Pa per s].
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
                -_c3*_c4 + _c3*b*u*numpy.where(numpy.greater(u, 0), C*numpy.sqrt(numpy.maximum(P - p_plus, SQRT_FLOOR)), numpy.where(_c5, 0, C*numpy.sqrt(numpy.maximum(p_plus, SQRT_FLOOR))))/A_plus,
                _c4*_c6 - _c6*b*u*numpy.where(numpy.less(u, 0), C*numpy.sqrt(numpy.maximum(P - p_minus, SQRT_FLOOR)), numpy.where(_c5, 0, C*numpy.sqrt(numpy.maximum(p_minus, SQRT_FLOOR))))/A_minus,
            ],
            (4,),
        )


def rhs_jacobian(x, u, theta):
    """State Jacobian d(dx/dt)/dx, exact: NaN outside Omega where a square-root radicand is negative.

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    u : array_like, shape (...)
        Input (u) [m].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    jac_xdot_x : numpy.ndarray, shape (4, 4, ...)
        State Jacobian d(dx/dt)/dx, exact: NaN outside Omega where a square-root radicand is negative.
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


def rhs_jacobian_guarded(x, u, theta):
    """State Jacobian d(dx/dt)/dx, square roots guarded (radicand floored at 1e-300): finite everywhere.

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    u : array_like, shape (...)
        Input (u) [m].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    jac_xdot_x : numpy.ndarray, shape (4, 4, ...)
        State Jacobian d(dx/dt)/dx, square roots guarded (radicand floored at 1e-300): finite everywhere.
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
        _c6 = numpy.sqrt(numpy.maximum(P - p_plus, SQRT_FLOOR))
        _c7 = numpy.greater(u, 0)
        _c8 = numpy.equal(u, 0)
        _c9 = numpy.sqrt(numpy.maximum(p_plus, SQRT_FLOOR))
        _c10 = b*u
        _c11 = _c10/A_plus
        _c12 = _c2**(-1.0)
        _c13 = (1/2)*C
        _c14 = _c1 - s
        _c15 = _c14**(-2.0)
        _c16 = numpy.sqrt(numpy.maximum(P - p_minus, SQRT_FLOOR))
        _c17 = numpy.less(u, 0)
        _c18 = numpy.sqrt(numpy.maximum(p_minus, SQRT_FLOOR))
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
    """Outputs (p_plus, p_minus, f, s) [Pa, Pa, N, m].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    y : numpy.ndarray, shape (4, ...)
        Outputs (p_plus, p_minus, f, s) [Pa, Pa, N, m].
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
    """Power-conjugate output y = g(x, u)^T grad H(x) [W per unit input].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    u : array_like, shape (...)
        Input (u) [m].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    y : numpy.ndarray, shape (...)
        Power-conjugate output y = g(x, u)^T grad H(x) [W per unit input].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    u = numpy.asarray(u, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = numpy.equal(u, 0)
        return _pack(
            [
                -b*numpy.where(numpy.greater(u, 0), C*numpy.sqrt(P - p_plus), numpy.where(_c0, 0, C*numpy.sqrt(p_plus))) + b*numpy.where(numpy.less(u, 0), C*numpy.sqrt(P - p_minus), numpy.where(_c0, 0, C*numpy.sqrt(p_minus))),
            ],
            (),
        )


def energy(x, theta):
    """Energy H(x) [J].

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    H : numpy.ndarray, shape (...)
        Energy H(x) [J].
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = (1/2)*L
        return _pack(
            [
                -A_plus*(_c0 + s)*(b + p_plus) - A_minus*(_c0 - s)*(b + p_minus) + (1/2)*p_m**2/M,
            ],
            (),
        )


def faces(x, theta):
    """Face expressions of Omega (s_upper, s_lower, p_plus_low, p_plus_high, p_minus_low, p_minus_high), >= 0 inside.

    Parameters
    ----------
    x : array_like, shape (4, ...)
        State (s, p_m, p_plus, p_minus) [m, kg*m/s, Pa, Pa].
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    margin : numpy.ndarray, shape (6, ...)
        Face expressions of Omega (s_upper, s_lower, p_plus_low, p_plus_high, p_minus_low, p_minus_high), >= 0 inside.
    """
    s, p_m, p_plus, p_minus = numpy.asarray(x, dtype=float)
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = (1/2)*L
        return _pack(
            [
                _c0 - s,
                _c0 + s,
                p_plus,
                P - p_plus,
                p_minus,
                P - p_minus,
            ],
            (6,),
        )


def linearized_A(theta):
    """State matrix A of the model linearized at s = 0, p_m = 0, p_plus = P/2, p_minus = P/2, u = 0.

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    A : numpy.ndarray, shape (4, 4, ...)
        State matrix A of the model linearized at s = 0, p_m = 0, p_plus = P/2, p_minus = P/2, u = 0.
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
    """Input matrix B of the linearized model [per unit input].

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    B : numpy.ndarray, shape (4, 1, ...)
        Input matrix B of the linearized model [per unit input].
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
    """Output matrix C of the linearized model.

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    C : numpy.ndarray, shape (4, 4, ...)
        Output matrix C of the linearized model.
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
    """Feedthrough D of the linearized model.

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].

    Returns
    -------
    D : numpy.ndarray, shape (4, 1, ...)
        Feedthrough D of the linearized model.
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
    """Gain |G(j omega)| of each output per unit input, omega in rad/s >= 0; at omega = 0 the limit omega -> 0+ (inf for an output with a pole at 0) [Pa/m, Pa/m, N/m, m/m].

    Parameters
    ----------
    theta : array_like, shape (8, ...)
        Parameters (M, D, L, A_plus, A_minus, b, C, P) [kg, N*s/m, m, m^2, m^2, Pa, sqrt(m^5/kg), Pa].
    omega : array_like, shape (...)
        Angular frequency [rad/s], >= 0.

    Returns
    -------
    gain : numpy.ndarray, shape (4, ...)
        Gain |G(j omega)| of each output per unit input, omega in rad/s >= 0; at omega = 0 the limit omega -> 0+ (inf for an output with a pole at 0) [Pa/m, Pa/m, N/m, m/m].
    """
    M, D, L, A_plus, A_minus, b, C, P = numpy.asarray(theta, dtype=float)
    omega = numpy.asarray(omega, dtype=float)
    with numpy.errstate(invalid="ignore", divide="ignore"):
        _c0 = omega**3
        _c1 = M**(-1.0)
        _c2 = 1j*_c1
        _c3 = 2*b
        _c4 = L**(-1.0)
        _c5 = _c1*_c4*omega**2
        _c6 = (-D*_c0*_c2 - _c5*(A_plus*_c3 + A_minus*_c3) + omega**4)**(-1.0)
        _c7 = A_plus**(-1.0)
        _c8 = numpy.sqrt(2)
        _c9 = numpy.sqrt(P)
        _c10 = C*_c8*_c9
        _c11 = _c10*b
        _c12 = _c11*_c7
        _c13 = 1j*_c0*_c4
        _c14 = D*_c5
        _c15 = L**(-2.0)
        _c16 = b**2
        _c17 = -2*A_plus*_c10*_c16 + 2*A_minus*C*_c16*_c8*_c9
        _c18 = A_minus**(-1.0)
        _c19 = _c11*_c18
        _c20 = _c2*omega
        _c21 = _c10*_c3
        _gain = _pack(
            [
                abs(_c6*(-1j*_c1*_c15*_c17*_c7*omega + _c12*_c13 + _c12*_c14)),
                abs(_c6*(_c13*_c19 + _c14*_c19 + _c15*_c17*_c18*_c20)),
                abs(_c6*(_c13*_c21 + _c14*_c21)),
                abs(_c20*_c21*_c4*_c6),
            ],
            (4,),
        )
        _at_zero = _pack([numpy.inf, numpy.inf, numpy.sqrt(2)*C*D*numpy.sqrt(P)/(A_plus + A_minus), numpy.inf], (4,))
        _at_zero = _at_zero.reshape(_at_zero.shape + (1,) * (_gain.ndim - _at_zero.ndim))
        return numpy.where(numpy.asarray(omega) == 0, _at_zero, _gain)
