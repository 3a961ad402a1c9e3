# Default value of every module flag. A SETUP file (paramfiles/setups/<name>.mk) sets the
# flags its scene needs; a flag given on the make command line overrides both.
# Each flag's values, and which of them exist yet, are listed in the Makefile (MODULE_VALUES).
POTENTIAL        ?= none
FRAME            ?= inertial
SELFGRAVITY      ?= 1
PMGRID           ?= 0
ADAPTIVE_GRAVSOFT ?= 0
EOS              ?= adiabatic
EXTERNALPRESSURE ?= 0
DRIVING          ?= 0
OUTFLOW          ?= 0
KERNEL           ?= cubic
