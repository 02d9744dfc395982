# GENERATED FILE -- do not edit. Written by `symhyd codegen` (symhyd 0.2.0).
# Builds libhydcyl.so from hydcyl.c with the system C compiler.
# Generated from the PortHamiltonianModel 'cylinder' (right-hand side, Jacobian, outputs, energy,
#   faces) and symhyd.symbolic.linearization (A, B, C, D and G(j omega), if present).
# Source-expression sha256: c2676ed5442650be9a8f1fd9ada60002baf769500ba63b792e3d360cdd033335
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
