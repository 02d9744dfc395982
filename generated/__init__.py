# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.1.0).
# Marks generated/ as the Python package `generated`.
# Generated from symhyd.models.hydraulic_cylinder.model.nominal_model (right-hand side, state Jacobian, output maps) and
#   symhyd.symbolic.linearization.linearized_model (A, B, C, D and G(j omega)).
# Source-expression sha256: 27d12e38a3ac44685e4e11111acfb26a05ec1bde22f4b2b77ebf3471cde97cf3
# Printed by: symhyd.codegen.files.
# Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
"""Code generated from the symhyd model by `symhyd codegen`.

- ``generated.hydcyl_numpy``: pure-numpy functions; needs only numpy.
- ``hydcyl.c``, ``hydcyl.h``: C library by casadi; build it with
  ``make -C generated`` (gives libhydcyl.so) or ``symhyd codegen --build``.
"""
