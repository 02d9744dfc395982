# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.2.0).
# Makes this folder a Python package.
# Generated from the PortHamiltonianModel 'cylinder' (right-hand side, Jacobian, outputs, energy,
#   faces) and symhyd.symbolic.linearization (A, B, C, D and G(j omega), if present).
# Source-expression sha256: c2676ed5442650be9a8f1fd9ada60002baf769500ba63b792e3d360cdd033335
# Printed by: symhyd.codegen.files.
# Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
"""Code generated from the symhyd model 'cylinder' by `symhyd codegen`.

- ``hydcyl_numpy``: pure-numpy functions; needs only numpy.
- ``hydcyl.c``, ``hydcyl.h``: C library by casadi; build it with
  ``make`` here (gives libhydcyl.so) or ``symhyd codegen --build``.
"""
