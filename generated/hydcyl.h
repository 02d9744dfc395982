/*
 * GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.2.0).
 * Declarations for hydcyl.c.
 * Generated from the PortHamiltonianModel 'cylinder' (right-hand side, Jacobian, outputs, energy,
 *   faces) and symhyd.symbolic.linearization (A, B, C, D and G(j omega), if present).
 * Source-expression sha256: c2676ed5442650be9a8f1fd9ada60002baf769500ba63b792e3d360cdd033335
 * Printed by: casadi 3.8.2 CodeGenerator (symhyd.codegen.c_backend).
 * Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
 */
#ifndef HYDCYL_H
#define HYDCYL_H
/*
 * Argument layout of the hydcyl_* functions (casadi calling convention:
 *   int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
 *   arg[i] points to input i, a dense column vector; res[j] to output j, stored in
 *   its sparsity pattern (compressed column; f_sparsity_out(j) gives it at run time).
 * Exact vs guarded: rhs and rhs_jacobian are exact, NaN outside Omega where a
 *   square-root radicand is negative; rhs_guarded and rhs_jacobian_guarded floor
 *   every radicand at 1e-300 (finite everywhere, equal inside Omega). The numpy
 *   module has the same functions under the same names with the same behaviour.
 * hydcyl_rhs: Right-hand side dx/dt, exact: NaN outside Omega where a square-root radicand is negative [m, kg*m/s, Pa, Pa per s].
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] u[1] = (u [m])
 *   arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] xdot: dense 4
 * hydcyl_rhs_guarded: Right-hand side dx/dt, square roots guarded (radicand floored at 1e-300): finite everywhere [m, kg*m/s, Pa, Pa per s].
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] u[1] = (u [m])
 *   arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] xdot: dense 4
 * hydcyl_rhs_jacobian: State Jacobian d(dx/dt)/dx, exact: NaN outside Omega where a square-root radicand is negative.
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] u[1] = (u [m])
 *   arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] jac_xdot_x: dense 4x4, column-major
 *   sparsity: 10 structurally nonzero entries (row,col), others 0:
 *     (2,0) (3,0) (0,1) (1,1) (2,1) (3,1) (1,2) (2,2) (1,3) (3,3)
 * hydcyl_rhs_jacobian_guarded: State Jacobian d(dx/dt)/dx, square roots guarded (radicand floored at 1e-300): finite everywhere.
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] u[1] = (u [m])
 *   arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] jac_xdot_x: dense 4x4, column-major
 *   sparsity: 10 structurally nonzero entries (row,col), others 0:
 *     (2,0) (3,0) (0,1) (1,1) (2,1) (3,1) (1,2) (2,2) (1,3) (3,3)
 * hydcyl_outputs: Outputs (p_plus, p_minus, f, s) [Pa, Pa, N, m].
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] y: dense 4
 * hydcyl_port_output: Power-conjugate output y = g(x, u)^T grad H(x) [W per unit input].
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] u[1] = (u [m])
 *   arg[2] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] y: dense 1
 * hydcyl_energy: Energy H(x) [J].
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] H: dense 1
 * hydcyl_faces: Face expressions of Omega (s_upper, s_lower, p_plus_low, p_plus_high, p_minus_low, p_minus_high), >= 0 inside.
 *   arg[0] x[4] = (s [m], p_m [kg*m/s], p_plus [Pa], p_minus [Pa])
 *   arg[1] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] margin: dense 6
 * hydcyl_linearized_A: State matrix A of the model linearized at s = 0, p_m = 0, p_plus = P/2, p_minus = P/2, u = 0.
 *   arg[0] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] A: dense 4x4, column-major
 * hydcyl_linearized_B: Input matrix B of the linearized model [per unit input].
 *   arg[0] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] B: dense 4
 * hydcyl_linearized_C: Output matrix C of the linearized model.
 *   arg[0] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] C: dense 4x4, column-major
 * hydcyl_linearized_D: Feedthrough D of the linearized model.
 *   arg[0] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   res[0] D: dense 4
 * hydcyl_tf_gain: Gain |G(j omega)| of each output per unit input, omega in rad/s >= 0; at omega = 0 the limit omega -> 0+ (inf for an output with a pole at 0) [Pa/m, Pa/m, N/m, m/m].
 *   arg[0] theta[8] = (M [kg], D [N*s/m], L [m], A_plus [m^2], A_minus [m^2], b [Pa], C [sqrt(m^5/kg)], P [Pa])
 *   arg[1] omega[1] = (omega [rad/s])
 *   res[0] gain: dense 4
 */
/* This file was automatically generated by CasADi 3.8.2.
 *  It consists of: 
 *   1) content generated by CasADi runtime: not copyrighted
 *   2) template code copied from CasADi source: permissively licensed (MIT-0)
 *   3) user code: owned by the user
 *
 */
#ifdef __cplusplus
extern "C" {
#endif

#ifndef casadi_real
#define casadi_real double
#endif

#ifndef casadi_int
#define casadi_int long long int
#endif

int hydcyl_rhs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_rhs_checkout(void);
void hydcyl_rhs_release(int mem);
void hydcyl_rhs_incref(void);
void hydcyl_rhs_decref(void);
casadi_int hydcyl_rhs_n_in(void);
casadi_int hydcyl_rhs_n_out(void);
casadi_real hydcyl_rhs_default_in(casadi_int i);
const char* hydcyl_rhs_name_in(casadi_int i);
const char* hydcyl_rhs_name_out(casadi_int i);
const casadi_int* hydcyl_rhs_sparsity_in(casadi_int i);
const casadi_int* hydcyl_rhs_sparsity_out(casadi_int i);
int hydcyl_rhs_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_rhs_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_rhs_SZ_ARG 3
#define hydcyl_rhs_SZ_RES 1
#define hydcyl_rhs_SZ_IW 0
#define hydcyl_rhs_SZ_W 0
int jac_hydcyl_rhs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int jac_hydcyl_rhs_checkout(void);
void jac_hydcyl_rhs_release(int mem);
void jac_hydcyl_rhs_incref(void);
void jac_hydcyl_rhs_decref(void);
casadi_int jac_hydcyl_rhs_n_in(void);
casadi_int jac_hydcyl_rhs_n_out(void);
casadi_real jac_hydcyl_rhs_default_in(casadi_int i);
const char* jac_hydcyl_rhs_name_in(casadi_int i);
const char* jac_hydcyl_rhs_name_out(casadi_int i);
const casadi_int* jac_hydcyl_rhs_sparsity_in(casadi_int i);
const casadi_int* jac_hydcyl_rhs_sparsity_out(casadi_int i);
int jac_hydcyl_rhs_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int jac_hydcyl_rhs_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define jac_hydcyl_rhs_SZ_ARG 4
#define jac_hydcyl_rhs_SZ_RES 3
#define jac_hydcyl_rhs_SZ_IW 0
#define jac_hydcyl_rhs_SZ_W 0
int fwd1_hydcyl_rhs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int fwd1_hydcyl_rhs_checkout(void);
void fwd1_hydcyl_rhs_release(int mem);
void fwd1_hydcyl_rhs_incref(void);
void fwd1_hydcyl_rhs_decref(void);
casadi_int fwd1_hydcyl_rhs_n_in(void);
casadi_int fwd1_hydcyl_rhs_n_out(void);
casadi_real fwd1_hydcyl_rhs_default_in(casadi_int i);
const char* fwd1_hydcyl_rhs_name_in(casadi_int i);
const char* fwd1_hydcyl_rhs_name_out(casadi_int i);
const casadi_int* fwd1_hydcyl_rhs_sparsity_in(casadi_int i);
const casadi_int* fwd1_hydcyl_rhs_sparsity_out(casadi_int i);
int fwd1_hydcyl_rhs_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int fwd1_hydcyl_rhs_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define fwd1_hydcyl_rhs_SZ_ARG 7
#define fwd1_hydcyl_rhs_SZ_RES 1
#define fwd1_hydcyl_rhs_SZ_IW 0
#define fwd1_hydcyl_rhs_SZ_W 0
int adj1_hydcyl_rhs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int adj1_hydcyl_rhs_checkout(void);
void adj1_hydcyl_rhs_release(int mem);
void adj1_hydcyl_rhs_incref(void);
void adj1_hydcyl_rhs_decref(void);
casadi_int adj1_hydcyl_rhs_n_in(void);
casadi_int adj1_hydcyl_rhs_n_out(void);
casadi_real adj1_hydcyl_rhs_default_in(casadi_int i);
const char* adj1_hydcyl_rhs_name_in(casadi_int i);
const char* adj1_hydcyl_rhs_name_out(casadi_int i);
const casadi_int* adj1_hydcyl_rhs_sparsity_in(casadi_int i);
const casadi_int* adj1_hydcyl_rhs_sparsity_out(casadi_int i);
int adj1_hydcyl_rhs_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int adj1_hydcyl_rhs_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define adj1_hydcyl_rhs_SZ_ARG 5
#define adj1_hydcyl_rhs_SZ_RES 3
#define adj1_hydcyl_rhs_SZ_IW 0
#define adj1_hydcyl_rhs_SZ_W 0
int hydcyl_rhs_guarded(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_rhs_guarded_checkout(void);
void hydcyl_rhs_guarded_release(int mem);
void hydcyl_rhs_guarded_incref(void);
void hydcyl_rhs_guarded_decref(void);
casadi_int hydcyl_rhs_guarded_n_in(void);
casadi_int hydcyl_rhs_guarded_n_out(void);
casadi_real hydcyl_rhs_guarded_default_in(casadi_int i);
const char* hydcyl_rhs_guarded_name_in(casadi_int i);
const char* hydcyl_rhs_guarded_name_out(casadi_int i);
const casadi_int* hydcyl_rhs_guarded_sparsity_in(casadi_int i);
const casadi_int* hydcyl_rhs_guarded_sparsity_out(casadi_int i);
int hydcyl_rhs_guarded_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_rhs_guarded_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_rhs_guarded_SZ_ARG 3
#define hydcyl_rhs_guarded_SZ_RES 1
#define hydcyl_rhs_guarded_SZ_IW 0
#define hydcyl_rhs_guarded_SZ_W 0
int jac_hydcyl_rhs_guarded(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int jac_hydcyl_rhs_guarded_checkout(void);
void jac_hydcyl_rhs_guarded_release(int mem);
void jac_hydcyl_rhs_guarded_incref(void);
void jac_hydcyl_rhs_guarded_decref(void);
casadi_int jac_hydcyl_rhs_guarded_n_in(void);
casadi_int jac_hydcyl_rhs_guarded_n_out(void);
casadi_real jac_hydcyl_rhs_guarded_default_in(casadi_int i);
const char* jac_hydcyl_rhs_guarded_name_in(casadi_int i);
const char* jac_hydcyl_rhs_guarded_name_out(casadi_int i);
const casadi_int* jac_hydcyl_rhs_guarded_sparsity_in(casadi_int i);
const casadi_int* jac_hydcyl_rhs_guarded_sparsity_out(casadi_int i);
int jac_hydcyl_rhs_guarded_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int jac_hydcyl_rhs_guarded_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define jac_hydcyl_rhs_guarded_SZ_ARG 4
#define jac_hydcyl_rhs_guarded_SZ_RES 3
#define jac_hydcyl_rhs_guarded_SZ_IW 0
#define jac_hydcyl_rhs_guarded_SZ_W 0
int fwd1_hydcyl_rhs_guarded(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int fwd1_hydcyl_rhs_guarded_checkout(void);
void fwd1_hydcyl_rhs_guarded_release(int mem);
void fwd1_hydcyl_rhs_guarded_incref(void);
void fwd1_hydcyl_rhs_guarded_decref(void);
casadi_int fwd1_hydcyl_rhs_guarded_n_in(void);
casadi_int fwd1_hydcyl_rhs_guarded_n_out(void);
casadi_real fwd1_hydcyl_rhs_guarded_default_in(casadi_int i);
const char* fwd1_hydcyl_rhs_guarded_name_in(casadi_int i);
const char* fwd1_hydcyl_rhs_guarded_name_out(casadi_int i);
const casadi_int* fwd1_hydcyl_rhs_guarded_sparsity_in(casadi_int i);
const casadi_int* fwd1_hydcyl_rhs_guarded_sparsity_out(casadi_int i);
int fwd1_hydcyl_rhs_guarded_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int fwd1_hydcyl_rhs_guarded_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define fwd1_hydcyl_rhs_guarded_SZ_ARG 7
#define fwd1_hydcyl_rhs_guarded_SZ_RES 1
#define fwd1_hydcyl_rhs_guarded_SZ_IW 0
#define fwd1_hydcyl_rhs_guarded_SZ_W 0
int adj1_hydcyl_rhs_guarded(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int adj1_hydcyl_rhs_guarded_checkout(void);
void adj1_hydcyl_rhs_guarded_release(int mem);
void adj1_hydcyl_rhs_guarded_incref(void);
void adj1_hydcyl_rhs_guarded_decref(void);
casadi_int adj1_hydcyl_rhs_guarded_n_in(void);
casadi_int adj1_hydcyl_rhs_guarded_n_out(void);
casadi_real adj1_hydcyl_rhs_guarded_default_in(casadi_int i);
const char* adj1_hydcyl_rhs_guarded_name_in(casadi_int i);
const char* adj1_hydcyl_rhs_guarded_name_out(casadi_int i);
const casadi_int* adj1_hydcyl_rhs_guarded_sparsity_in(casadi_int i);
const casadi_int* adj1_hydcyl_rhs_guarded_sparsity_out(casadi_int i);
int adj1_hydcyl_rhs_guarded_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int adj1_hydcyl_rhs_guarded_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define adj1_hydcyl_rhs_guarded_SZ_ARG 5
#define adj1_hydcyl_rhs_guarded_SZ_RES 3
#define adj1_hydcyl_rhs_guarded_SZ_IW 0
#define adj1_hydcyl_rhs_guarded_SZ_W 0
int hydcyl_rhs_jacobian(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_rhs_jacobian_checkout(void);
void hydcyl_rhs_jacobian_release(int mem);
void hydcyl_rhs_jacobian_incref(void);
void hydcyl_rhs_jacobian_decref(void);
casadi_int hydcyl_rhs_jacobian_n_in(void);
casadi_int hydcyl_rhs_jacobian_n_out(void);
casadi_real hydcyl_rhs_jacobian_default_in(casadi_int i);
const char* hydcyl_rhs_jacobian_name_in(casadi_int i);
const char* hydcyl_rhs_jacobian_name_out(casadi_int i);
const casadi_int* hydcyl_rhs_jacobian_sparsity_in(casadi_int i);
const casadi_int* hydcyl_rhs_jacobian_sparsity_out(casadi_int i);
int hydcyl_rhs_jacobian_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_rhs_jacobian_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_rhs_jacobian_SZ_ARG 3
#define hydcyl_rhs_jacobian_SZ_RES 1
#define hydcyl_rhs_jacobian_SZ_IW 0
#define hydcyl_rhs_jacobian_SZ_W 0
int hydcyl_rhs_jacobian_guarded(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_rhs_jacobian_guarded_checkout(void);
void hydcyl_rhs_jacobian_guarded_release(int mem);
void hydcyl_rhs_jacobian_guarded_incref(void);
void hydcyl_rhs_jacobian_guarded_decref(void);
casadi_int hydcyl_rhs_jacobian_guarded_n_in(void);
casadi_int hydcyl_rhs_jacobian_guarded_n_out(void);
casadi_real hydcyl_rhs_jacobian_guarded_default_in(casadi_int i);
const char* hydcyl_rhs_jacobian_guarded_name_in(casadi_int i);
const char* hydcyl_rhs_jacobian_guarded_name_out(casadi_int i);
const casadi_int* hydcyl_rhs_jacobian_guarded_sparsity_in(casadi_int i);
const casadi_int* hydcyl_rhs_jacobian_guarded_sparsity_out(casadi_int i);
int hydcyl_rhs_jacobian_guarded_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_rhs_jacobian_guarded_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_rhs_jacobian_guarded_SZ_ARG 3
#define hydcyl_rhs_jacobian_guarded_SZ_RES 1
#define hydcyl_rhs_jacobian_guarded_SZ_IW 0
#define hydcyl_rhs_jacobian_guarded_SZ_W 0
int hydcyl_outputs(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_outputs_checkout(void);
void hydcyl_outputs_release(int mem);
void hydcyl_outputs_incref(void);
void hydcyl_outputs_decref(void);
casadi_int hydcyl_outputs_n_in(void);
casadi_int hydcyl_outputs_n_out(void);
casadi_real hydcyl_outputs_default_in(casadi_int i);
const char* hydcyl_outputs_name_in(casadi_int i);
const char* hydcyl_outputs_name_out(casadi_int i);
const casadi_int* hydcyl_outputs_sparsity_in(casadi_int i);
const casadi_int* hydcyl_outputs_sparsity_out(casadi_int i);
int hydcyl_outputs_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_outputs_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_outputs_SZ_ARG 2
#define hydcyl_outputs_SZ_RES 1
#define hydcyl_outputs_SZ_IW 0
#define hydcyl_outputs_SZ_W 0
int hydcyl_port_output(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_port_output_checkout(void);
void hydcyl_port_output_release(int mem);
void hydcyl_port_output_incref(void);
void hydcyl_port_output_decref(void);
casadi_int hydcyl_port_output_n_in(void);
casadi_int hydcyl_port_output_n_out(void);
casadi_real hydcyl_port_output_default_in(casadi_int i);
const char* hydcyl_port_output_name_in(casadi_int i);
const char* hydcyl_port_output_name_out(casadi_int i);
const casadi_int* hydcyl_port_output_sparsity_in(casadi_int i);
const casadi_int* hydcyl_port_output_sparsity_out(casadi_int i);
int hydcyl_port_output_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_port_output_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_port_output_SZ_ARG 3
#define hydcyl_port_output_SZ_RES 1
#define hydcyl_port_output_SZ_IW 0
#define hydcyl_port_output_SZ_W 0
int hydcyl_energy(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_energy_checkout(void);
void hydcyl_energy_release(int mem);
void hydcyl_energy_incref(void);
void hydcyl_energy_decref(void);
casadi_int hydcyl_energy_n_in(void);
casadi_int hydcyl_energy_n_out(void);
casadi_real hydcyl_energy_default_in(casadi_int i);
const char* hydcyl_energy_name_in(casadi_int i);
const char* hydcyl_energy_name_out(casadi_int i);
const casadi_int* hydcyl_energy_sparsity_in(casadi_int i);
const casadi_int* hydcyl_energy_sparsity_out(casadi_int i);
int hydcyl_energy_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_energy_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_energy_SZ_ARG 2
#define hydcyl_energy_SZ_RES 1
#define hydcyl_energy_SZ_IW 0
#define hydcyl_energy_SZ_W 0
int hydcyl_faces(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_faces_checkout(void);
void hydcyl_faces_release(int mem);
void hydcyl_faces_incref(void);
void hydcyl_faces_decref(void);
casadi_int hydcyl_faces_n_in(void);
casadi_int hydcyl_faces_n_out(void);
casadi_real hydcyl_faces_default_in(casadi_int i);
const char* hydcyl_faces_name_in(casadi_int i);
const char* hydcyl_faces_name_out(casadi_int i);
const casadi_int* hydcyl_faces_sparsity_in(casadi_int i);
const casadi_int* hydcyl_faces_sparsity_out(casadi_int i);
int hydcyl_faces_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_faces_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_faces_SZ_ARG 2
#define hydcyl_faces_SZ_RES 1
#define hydcyl_faces_SZ_IW 0
#define hydcyl_faces_SZ_W 0
int hydcyl_linearized_A(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_linearized_A_checkout(void);
void hydcyl_linearized_A_release(int mem);
void hydcyl_linearized_A_incref(void);
void hydcyl_linearized_A_decref(void);
casadi_int hydcyl_linearized_A_n_in(void);
casadi_int hydcyl_linearized_A_n_out(void);
casadi_real hydcyl_linearized_A_default_in(casadi_int i);
const char* hydcyl_linearized_A_name_in(casadi_int i);
const char* hydcyl_linearized_A_name_out(casadi_int i);
const casadi_int* hydcyl_linearized_A_sparsity_in(casadi_int i);
const casadi_int* hydcyl_linearized_A_sparsity_out(casadi_int i);
int hydcyl_linearized_A_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_linearized_A_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_linearized_A_SZ_ARG 1
#define hydcyl_linearized_A_SZ_RES 1
#define hydcyl_linearized_A_SZ_IW 0
#define hydcyl_linearized_A_SZ_W 0
int hydcyl_linearized_B(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_linearized_B_checkout(void);
void hydcyl_linearized_B_release(int mem);
void hydcyl_linearized_B_incref(void);
void hydcyl_linearized_B_decref(void);
casadi_int hydcyl_linearized_B_n_in(void);
casadi_int hydcyl_linearized_B_n_out(void);
casadi_real hydcyl_linearized_B_default_in(casadi_int i);
const char* hydcyl_linearized_B_name_in(casadi_int i);
const char* hydcyl_linearized_B_name_out(casadi_int i);
const casadi_int* hydcyl_linearized_B_sparsity_in(casadi_int i);
const casadi_int* hydcyl_linearized_B_sparsity_out(casadi_int i);
int hydcyl_linearized_B_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_linearized_B_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_linearized_B_SZ_ARG 1
#define hydcyl_linearized_B_SZ_RES 1
#define hydcyl_linearized_B_SZ_IW 0
#define hydcyl_linearized_B_SZ_W 0
int hydcyl_linearized_C(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_linearized_C_checkout(void);
void hydcyl_linearized_C_release(int mem);
void hydcyl_linearized_C_incref(void);
void hydcyl_linearized_C_decref(void);
casadi_int hydcyl_linearized_C_n_in(void);
casadi_int hydcyl_linearized_C_n_out(void);
casadi_real hydcyl_linearized_C_default_in(casadi_int i);
const char* hydcyl_linearized_C_name_in(casadi_int i);
const char* hydcyl_linearized_C_name_out(casadi_int i);
const casadi_int* hydcyl_linearized_C_sparsity_in(casadi_int i);
const casadi_int* hydcyl_linearized_C_sparsity_out(casadi_int i);
int hydcyl_linearized_C_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_linearized_C_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_linearized_C_SZ_ARG 1
#define hydcyl_linearized_C_SZ_RES 1
#define hydcyl_linearized_C_SZ_IW 0
#define hydcyl_linearized_C_SZ_W 0
int hydcyl_linearized_D(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_linearized_D_checkout(void);
void hydcyl_linearized_D_release(int mem);
void hydcyl_linearized_D_incref(void);
void hydcyl_linearized_D_decref(void);
casadi_int hydcyl_linearized_D_n_in(void);
casadi_int hydcyl_linearized_D_n_out(void);
casadi_real hydcyl_linearized_D_default_in(casadi_int i);
const char* hydcyl_linearized_D_name_in(casadi_int i);
const char* hydcyl_linearized_D_name_out(casadi_int i);
const casadi_int* hydcyl_linearized_D_sparsity_in(casadi_int i);
const casadi_int* hydcyl_linearized_D_sparsity_out(casadi_int i);
int hydcyl_linearized_D_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_linearized_D_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_linearized_D_SZ_ARG 1
#define hydcyl_linearized_D_SZ_RES 1
#define hydcyl_linearized_D_SZ_IW 0
#define hydcyl_linearized_D_SZ_W 0
int hydcyl_tf_gain(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int hydcyl_tf_gain_checkout(void);
void hydcyl_tf_gain_release(int mem);
void hydcyl_tf_gain_incref(void);
void hydcyl_tf_gain_decref(void);
casadi_int hydcyl_tf_gain_n_in(void);
casadi_int hydcyl_tf_gain_n_out(void);
casadi_real hydcyl_tf_gain_default_in(casadi_int i);
const char* hydcyl_tf_gain_name_in(casadi_int i);
const char* hydcyl_tf_gain_name_out(casadi_int i);
const casadi_int* hydcyl_tf_gain_sparsity_in(casadi_int i);
const casadi_int* hydcyl_tf_gain_sparsity_out(casadi_int i);
int hydcyl_tf_gain_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
int hydcyl_tf_gain_work_bytes(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw, casadi_int *sz_w);
#define hydcyl_tf_gain_SZ_ARG 2
#define hydcyl_tf_gain_SZ_RES 1
#define hydcyl_tf_gain_SZ_IW 0
#define hydcyl_tf_gain_SZ_W 0
void hydcyl_casadi_version(int* major, int* minor, int* patch);
int hydcyl_casadi_int_size(void);
int hydcyl_casadi_real_size(void);
#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* HYDCYL_H */
