# gcturb — make [SETUP=name] [FLAG=value ...] [BUILD=dir] | make test | make clean
# See README.md, "Building". A SETUP file (paramfiles/setups/<name>.mk) is a list of module
# flags; any flag can also be given here to compose a build.

SETUP ?= generic
SETUP_FILE := paramfiles/setups/$(SETUP).mk
ifeq ($(wildcard $(SETUP_FILE)),)
$(error SETUP=$(SETUP): there is no $(SETUP_FILE); the setups are: $(filter-out defaults,$(basename $(notdir $(wildcard paramfiles/setups/*.mk)))))
endif
include $(SETUP_FILE)
include paramfiles/setups/defaults.mk

# --- module flags: every value, and the values that exist in this version -----------------
FLAGS := POTENTIAL FRAME SELFGRAVITY PMGRID ADAPTIVE_GRAVSOFT EOS EXTERNALPRESSURE DRIVING OUTFLOW KERNEL
VALUES_POTENTIAL        := none zhao_bar smbh_nsc
VALUES_FRAME            := inertial rotating
VALUES_SELFGRAVITY      := 0 1
VALUES_ADAPTIVE_GRAVSOFT := 0 1
VALUES_EOS              := adiabatic isothermal
VALUES_EXTERNALPRESSURE := 0 1
VALUES_DRIVING          := 0 1
VALUES_OUTFLOW          := 0 1
VALUES_KERNEL           := cubic wendland_c2 wendland_c4
EXISTS_POTENTIAL        := none zhao_bar smbh_nsc
EXISTS_FRAME            := inertial rotating
EXISTS_SELFGRAVITY      := 0 1
# 1: gas softening tied to the smoothing length (Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS)
EXISTS_ADAPTIVE_GRAVSOFT := 0 1
EXISTS_EOS              := adiabatic isothermal
# SPH is in the time loop: every kernel and P_ext exist.
EXISTS_EXTERNALPRESSURE := 0 1
# DRIVING=1: F(rho) = sqrt(G rho) and rho^-1/4 use the gas densities: SPH's, or with no SPH
# force in the loop the ICs' Density block.
EXISTS_DRIVING          := 0 1
EXISTS_OUTFLOW          := 0 1
EXISTS_KERNEL           := cubic wendland_c2 wendland_c4

define check_flag
ifneq ($$(words $$($(1))),1)
$$(error $(1)='$$($(1))': give exactly one value)
endif
ifneq ($(1),PMGRID)
ifeq ($$(filter $$($(1)),$$(VALUES_$(1))),)
$$(error $(1)=$$($(1)) is not a value of $(1); the values are: $$(VALUES_$(1)))
endif
ifeq ($$(filter $$($(1)),$$(EXISTS_$(1))),)
$$(error $(1)=$$($(1)): that module is not in gcturb yet (this version has $(1)=$$(EXISTS_$(1))))
endif
endif
endef
$(foreach f,$(FLAGS),$(eval $(call check_flag,$(f))))
ifneq ($(shell echo '$(PMGRID)' | grep -Ex '[0-9]+'),$(PMGRID))
$(error PMGRID=$(PMGRID): give the mesh size as a whole number, 0 for no PM)
endif
# PMGRID > 0: TreePM self-gravity with a PMGRID^3 mesh (src/gravity/pm_force.hpp); needs
# SELFGRAVITY=1 and at least 8 cells.
ifneq ($(PMGRID),0)
ifneq ($(SELFGRAVITY),1)
$(error PMGRID=$(PMGRID): the PM mesh is self-gravity; it needs SELFGRAVITY=1)
endif
ifeq ($(shell test $(PMGRID) -ge 8 && echo ok),)
$(error PMGRID=$(PMGRID): the mesh needs at least 8 cells per side)
endif
endif

index_of = $(words $(call _upto,$(1),$(2)))
_upto = $(if $(filter $(1),$(firstword $(2))),$(1),$(firstword $(2)) $(call _upto,$(1),$(wordlist 2,$(words $(2)),$(2))))
code_of = $(shell echo $$(( $(call index_of,$($(1)),$(VALUES_$(1))) - 1 )))

# --- where the build goes: build/<setup>, or a name that spells out command-line flags -----
CMDLINE_FLAGS := $(strip $(foreach f,$(FLAGS) DEBUG,$(if $(filter command line,$(origin $(f))),$(f)$($(f)))))
BUILD ?= build/$(SETUP)$(if $(CMDLINE_FLAGS),+$(subst $(eval) ,+,$(CMDLINE_FLAGS)))
FLAG_LINE := SETUP=$(SETUP) $(foreach f,$(FLAGS),$(f)=$($(f))) DEBUG=$(DEBUG)

# --- toolchain ------------------------------------------------------------------------------
CXX := mpicxx
Q := $(if $(filter 1,$(V)),,@)
PYTHON ?= /usr/bin/python3
OPT ?= -O3 -march=native
ifeq ($(DEBUG),1)
OPT := -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined
endif
HDF5_CFLAGS := $(shell pkg-config --cflags hdf5 2>/dev/null)
HDF5_LIBS := $(shell pkg-config --libs hdf5 2>/dev/null)
VERSION := $(shell git describe --always --dirty 2>/dev/null || echo unknown)
MODULE_DEFINES := $(foreach f,POTENTIAL FRAME EOS KERNEL,-DGCTURB_$(f)=$(call code_of,$(f))) \
  -DGCTURB_SELFGRAVITY=$(SELFGRAVITY) -DGCTURB_PMGRID=$(PMGRID) -DGCTURB_ADAPTIVE_GRAVSOFT=$(ADAPTIVE_GRAVSOFT) \
  -DGCTURB_EXTERNALPRESSURE=$(EXTERNALPRESSURE) -DGCTURB_DRIVING=$(DRIVING) -DGCTURB_OUTFLOW=$(OUTFLOW) \
  -DGCTURB_SETUP_NAME='"$(SETUP)"' -DGCTURB_BUILD_FLAGS='"$(FLAG_LINE)"'
# -fno-math-errno: a loop calling sqrt vectorises only if sqrt need not set errno (gravity pair
# loops); nothing in gcturb reads errno after a math call.
# OpenMP: threads within a rank (the gravity tree walk runs over target groups in parallel).
COMMON_CXXFLAGS := -std=c++20 $(OPT) -fno-math-errno -DOMPI_SKIP_MPICXX -DMPICH_SKIP_MPICXX -Wall -Wextra -Wpedantic \
  -Wshadow -Werror=return-type -fopenmp -I. -Isrc $(HDF5_CFLAGS) -MMD -MP
CXXFLAGS := $(COMMON_CXXFLAGS) -I$(BUILD)/generated $(MODULE_DEFINES)
LDFLAGS += -fopenmp
LDLIBS := $(HDF5_LIBS) -lfftw3 -lpthread -lm
ifeq ($(DEBUG),1)
LDFLAGS += -fsanitize=address,undefined
endif

# Only the sources that see the module flags (config.hpp, a GCTURB_* macro or a generated
# header, directly or through headers) are compiled per setup; every other engine source is
# compiled once into $(COMMON) and shared by all setups, since the flags cannot change it.
COMMON := build/common$(if $(filter 1,$(DEBUG)),-debug)
ENGINE_SRC := $(filter-out src/main.cpp,$(wildcard src/*.cpp src/*/*.cpp potentials/*.cpp turbulence/*.cpp))
SETUP_SRC := $(filter $(shell sh scripts/config_dependents.sh "$(FLAGS)" src potentials turbulence),$(ENGINE_SRC))
COMMON_SRC := $(filter-out $(SETUP_SRC),$(ENGINE_SRC))
# The setup's own sources compile as one translation unit, $(BUILD)/generated/setup_sources.cpp
# (their #include lines): they all include simulation.hpp and every module header, whose parse
# and inline functions are most of each one's compile time, so one unit takes about a third of
# their separate times. SETUP_UNITY=0 compiles them one by one (quicker rebuilds of one file).
# version.cpp stays apart: its generated version.inc changes with every commit.
SETUP_UNITY ?= 1
ifeq ($(SETUP_UNITY),1)
UNITY_SRC := $(filter-out src/core/version.cpp,$(SETUP_SRC))
SETUP_OBJ := $(BUILD)/obj/setup_sources.o $(patsubst %.cpp,$(BUILD)/obj/%.o,$(filter-out $(UNITY_SRC),$(SETUP_SRC)))
else
SETUP_OBJ := $(patsubst %.cpp,$(BUILD)/obj/%.o,$(SETUP_SRC))
endif
ENGINE_OBJ := $(SETUP_OBJ) $(patsubst %.cpp,$(COMMON)/obj/%.o,$(COMMON_SRC))
UNIT_SRC := $(filter-out tests/unit/gtest_mpi_main.cpp,$(wildcard tests/unit/*.cpp))
UNIT_BIN := $(patsubst tests/unit/%.cpp,$(BUILD)/tests/%,$(UNIT_SRC))

# Keep the test main object (make would delete it as an intermediate and relink every time).
.SECONDARY:

.PHONY: all deps test test-deps unit-tests scalar-tests docs clean demo reference mutate stress bench bench-bins bench-turbulence FORCE
all: $(BUILD)/gcturb $(BUILD)/gcturb-cubes $(BUILD)/gcturb-ics

# The flags stamp: rewritten only when the flags change, and every object depends on it,
# so a build never reuses objects compiled with other flags.
$(BUILD)/flags.txt: FORCE
	@mkdir -p $(@D)
	@echo '$(FLAG_LINE) OPT=$(OPT)' | cmp -s - $@ || echo '$(FLAG_LINE) OPT=$(OPT)' > $@
FORCE:

# The version and the setups table, generated so that error messages can name the SETUP
# that provides a module.
$(BUILD)/generated/setups.inc: $(wildcard paramfiles/setups/*.mk) scripts/setups_table.sh
	@mkdir -p $(@D)
	@sh scripts/setups_table.sh paramfiles/setups > $@
$(BUILD)/generated/version.inc: FORCE
	@mkdir -p $(@D)
	@echo '"$(VERSION)"' | cmp -s - $@ || echo '"$(VERSION)"' > $@

# The generated headers are order-only here; the compiler's .d files make exactly the objects
# that include them depend on them.
$(BUILD)/obj/%.o: %.cpp $(BUILD)/flags.txt | $(BUILD)/generated/setups.inc $(BUILD)/generated/version.inc
	@mkdir -p $(@D)
	@echo "CXX $<"
	$(Q)$(CXX) $(CXXFLAGS) -c $< -o $@

$(BUILD)/generated/setup_sources.cpp: FORCE
	@mkdir -p $(@D)
	@printf '#include "%s"\n' $(UNITY_SRC) | cmp -s - $@ || printf '#include "%s"\n' $(UNITY_SRC) > $@
$(BUILD)/obj/setup_sources.o: $(BUILD)/generated/setup_sources.cpp $(BUILD)/flags.txt | $(BUILD)/generated/setups.inc $(BUILD)/generated/version.inc
	@mkdir -p $(@D)
	@echo "CXX $(UNITY_SRC)"
	$(Q)$(CXX) $(CXXFLAGS) -c $< -o $@

$(COMMON)/flags.txt: FORCE
	@mkdir -p $(@D)
	@echo 'OPT=$(OPT)' | cmp -s - $@ || echo 'OPT=$(OPT)' > $@
$(COMMON)/obj/%.o: %.cpp $(COMMON)/flags.txt
	@mkdir -p $(@D)
	@echo "CXX $<"
	$(Q)$(CXX) $(COMMON_CXXFLAGS) -c $< -o $@

$(BUILD)/libgcturb.a: $(ENGINE_OBJ)
	@rm -f $@
	@echo "AR $@"
	$(Q)ar rcs $@ $^

$(BUILD)/gcturb: $(BUILD)/obj/src/main.o $(BUILD)/libgcturb.a
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@
	@echo "built $@ ($(FLAG_LINE))"

# Tools: one program per turbulence/tools/*.cpp (not part of the engine library's glob). Their
# own sources see no module flag, so they are compiled once for all setups.
$(BUILD)/gcturb-cubes: $(COMMON)/obj/turbulence/tools/gcturb_cubes.o $(BUILD)/libgcturb.a
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@

# The scenes' initial conditions (ics/gcturb_ics.cpp; `gcturb-ics cmz|ring|cnd --help`).
$(BUILD)/gcturb-ics: $(COMMON)/obj/ics/gcturb_ics.o $(BUILD)/libgcturb.a
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@

# Benchmarks of the turbulence driving: one program per bench/turbulence/*.cpp.

$(BUILD)/tests/%: $(BUILD)/obj/tests/unit/%.o $(BUILD)/obj/tests/unit/gtest_mpi_main.o $(BUILD)/libgcturb.a
	@mkdir -p $(@D)
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ $(LDLIBS) -lgtest -lpthread -o $@

unit-tests: $(UNIT_BIN)

# The SIMD layer's plain side (sph/simd.hpp without AVX-512), which a native build on an
# AVX-512 machine never compiles: the layer's and the SPH kernels' unit tests built for
# x86-64-v2 (SSE4.2, no AVX) into build/x86-64-v2/tests, linked with the SPH objects of that
# build alone (the whole engine would double make test's compile time). make test runs them.
SCALAR := build/x86-64-v2
SCALAR_BIN := $(addprefix $(SCALAR)/tests/,test_simd test_kernel test_sph_density test_sph_forces test_sph_neighbours)
SCALAR_SPH_OBJ := $(patsubst %,$(SCALAR)/common/obj/src/sph/%.o,cell_grid gas_set ghosts neighbour_tree)
$(SCALAR_BIN): $(SCALAR)/tests/%: $(SCALAR)/obj/tests/unit/%.o $(SCALAR)/obj/tests/unit/gtest_mpi_main.o $(SCALAR_SPH_OBJ)
	@mkdir -p $(@D)
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ -lgtest -lpthread -o $@
scalar-tests:
	@$(MAKE) --no-print-directory SETUP=generic OPT="-O3 -march=x86-64-v2" BUILD=$(SCALAR) COMMON=$(SCALAR)/common $(SCALAR_BIN)

# --- benchmarks: one binary per bench/<area>/<name>.cpp, each prints its table and a
# machine-readable line (README.md, "Benchmarks"); `make bench` builds and runs all.
BENCH_SRC := $(wildcard bench/*/*.cpp)
BENCH_BIN := $(patsubst bench/%.cpp,$(BUILD)/bench/%,$(BENCH_SRC))
$(BUILD)/bench/%: $(BUILD)/obj/bench/%.o $(BUILD)/libgcturb.a
	@mkdir -p $(@D)
	@echo "LD $@"
	$(Q)$(CXX) $(LDFLAGS) $^ $(LDLIBS) -o $@
bench-bins: $(BENCH_BIN)
bench-turbulence: $(filter $(BUILD)/bench/turbulence/%,$(BENCH_BIN))
bench: $(BENCH_BIN)
	@for b in $(BENCH_BIN); do echo "== $$b"; $$b || exit 1; done
	@for s in bench/*/run.py; do echo "== $$s"; $(PYTHON) $$s || exit 1; done

# --- installing what is missing, testing, docs --------------------------------------------
deps:
	@sh scripts/install-deps.sh build
test-deps:
	@sh scripts/install-deps.sh test

# make test builds generic with the unit tests, then every other setup and the x86-64-v2 unit
# tests (scalar-tests), then runs every test;
# the last line is "N passed, N failed".
# Every setup of paramfiles/setups is built: the scenes' regression cases
# (tests/regression/cases.py) run REGRESSION_SETUPS, and every scene parameter file is parsed
# by its own setup's binary (tests/regression/test_paramfiles.py). The generic build makes
# every shared object of build/common first; the other setups then only compile their own
# sources (setup_sources.cpp, version.cpp, main.cpp), all setups at once under one job limit
# (a setup alone cannot keep the cores busy: its one unit takes most of its time).
REGRESSION_SETUPS := cmz ring cnd_lts
TEST_SETUPS := $(filter-out defaults generic,$(basename $(notdir $(wildcard paramfiles/setups/*.mk))))
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
test: test-deps
	@$(MAKE) --no-print-directory -j$(JOBS) SETUP=generic all unit-tests
	@$(MAKE) --no-print-directory -j$(JOBS) $(addprefix setup-build-,$(TEST_SETUPS)) scalar-tests
	@$(PYTHON) tests/run_tests.py --build build/generic --also-unit $(SCALAR)
setup-build-%:
	@$(MAKE) --no-print-directory SETUP=$* all

# The numerical-stability stress suite (tests/stress/run.py; docs/stress.md has the table): every
# case, each of which must run cleanly or stop naming the particle; make test runs the fast ones.
STRESS_SETUPS := cmz generic hydro bar_orbits
stress:
	@for s in $(STRESS_SETUPS); do $(MAKE) --no-print-directory -j$(JOBS) SETUP=$$s all || exit 1; done
	@$(PYTHON) tests/stress/run.py

docs: $(BUILD)/gcturb
	$(BUILD)/gcturb --parameters-markdown > docs/parameters.md

# The CMZ at small scale, from nothing to pictures in a few minutes (scripts/demo.sh says what
# it does; output in demo-output/).
demo:
	@sh scripts/demo.sh

# The regression references (tests/regression/cases.py): a deliberate act, from a committed
# state of the code; builds the scenes' setups one after the other first.
reference:
	@for s in $(REGRESSION_SETUPS); do $(MAKE) --no-print-directory -j$(JOBS) SETUP=$$s all || exit 1; done
	@$(PYTHON) tests/regression/cases.py --reference

# The mutation harness (tests/mutation/run.py): plants each one-line physics bug of
# tests/mutation/mutations.py in a scratch copy, rebuilds and runs the tests that should catch
# it; fails when one is caught by none. About an hour on 2 cores: before a release and when a
# physics file changes, not in every CI run.
mutate: test-deps
	@$(PYTHON) tests/mutation/run.py --report docs/mutation_report.md

clean:
	rm -rf build

-include $(ENGINE_OBJ:.o=.d) $(BUILD)/obj/src/main.d $(COMMON)/obj/turbulence/tools/gcturb_cubes.d $(COMMON)/obj/ics/gcturb_ics.d \
  $(BENCH_SRC:%.cpp=$(BUILD)/obj/%.d) $(UNIT_SRC:tests/unit/%.cpp=$(BUILD)/obj/tests/unit/%.d)
