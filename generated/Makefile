# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.1.0).
# Builds libhydcyl.so from hydcyl.c with the system C compiler.
# Generated from symhyd.models.hydraulic_cylinder.model.nominal_model (right-hand side, state Jacobian, output maps) and
#   symhyd.symbolic.linearization.linearized_model (A, B, C, D and G(j omega)).
# Source-expression sha256: 27d12e38a3ac44685e4e11111acfb26a05ec1bde22f4b2b77ebf3471cde97cf3
# Printed by: symhyd.codegen.files.
# Regenerate with `symhyd codegen`; `symhyd codegen --check` fails when stale.
CC ?= cc
CFLAGS ?= -O2 -fPIC
LDLIBS = -lm

all: libhydcyl.so

libhydcyl.so: hydcyl.c hydcyl.h
	$(CC) $(CFLAGS) -shared -o $@ hydcyl.c $(LDLIBS)

clean:
	rm -f libhydcyl.so

.PHONY: all clean
