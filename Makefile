# Vehicle powertrain study: Modelica -> FMI 2.0 FMUs -> Python co-simulation.
# `make test` and `make run` work on a fresh machine: they create the virtual environment first.

# Independent prerequisites (the FMUs, the C libraries) are made on every core; not when
# cleaning, which must not run beside a build.
ifeq ($(filter clean,$(MAKECMDGOALS)),)
MAKEFLAGS += --jobs=$(shell nproc 2>/dev/null || echo 1)
endif

PYTHON   ?= python3
VENV     := .venv
PY       := $(VENV)/bin/python
FMU_DIR  := build/fmus
# The same FMUs in FMI 3.0 (python -m fmus build --fmi 3): the same model.c and runtime, the
# FMI 3.0 API over it (docs/fmi3.md).
FMU3_DIR := build/fmus3

# The FMUs this project defines, as <file name>=<Modelica class> (the one list of them).
FMU_MODELS := \
	EngineTC=HMMWV.Subsystems.EngineTC \
	ATGearbox=HMMWV.Subsystems.ATGearbox \
	AT4Gearbox=HMMWV.Subsystems.AT4Gearbox \
	CVT=HMMWV.Subsystems.CVT \
	Vehicle=HMMWV.Subsystems.Vehicle \
	VehicleAT=HMMWV.Vehicles.VehicleAT \
	VehicleAT4=HMMWV.Vehicles.VehicleAT4 \
	VehicleCVT=HMMWV.Vehicles.VehicleCVT \
	SpeedController=SpeedControl.SpeedController

FMU_FILES := $(foreach m,$(FMU_MODELS),$(FMU_DIR)/$(firstword $(subst =, ,$(m))).fmu)
FMU3_FILES := $(foreach m,$(FMU_MODELS),$(FMU3_DIR)/$(firstword $(subst =, ,$(m))).fmu)
class_of   = $(word 2,$(subst =, ,$(filter $(1)=%,$(FMU_MODELS))))
package_of = modelica/$(firstword $(subst ., ,$(call class_of,$(1))))
EXPORTER   := $(wildcard fmus/*.py fmus/*/*.py fmus/runtime/*.c fmus/runtime/*.h fmus/runtime/fmi2/*.h \
                        fmus/runtime/fmi3/*.h)
# The master's hot loop in C (cosim/loop.c, loaded by cosim/compiled.py). Same operations in the
# same order as the Python loop, for results equal to the bit: no fused multiply-add, no -ffast-math.
LOOP_LIB   := build/cosim/libcosimloop.so
LOOP_FLAGS := -std=c99 -O2 -fPIC -shared -ffp-contract=off -Wall -Wextra -pedantic -Werror
# The loops' four FMI 2.0 calls over an FMI 3.0 FMU's functions (cosim/fmi3.py; built there too
# when missing).
SHIM_LIB   := build/cosim/libfmi3shim.so
# The results CSV's number formatting (cosim/csvformat.c, loaded by cosim/results.py): the bytes
# Python's '%.10g' writes, five times faster; without it the CSV is written in Python.
CSV_LIB    := build/cosim/libcsvformat.so

.PHONY: all venv fmus loop ssp foreign-fmus fmi-sim fmi-sim-path run verify study cycles sweep msl lint test check bench docs clean
all: fmus loop

venv: $(VENV)/.installed
# pip compiles the packages' bytecode one file after another (half of its 52 s here); compileall
# does the same on every core.
$(VENV)/.installed: requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --no-compile -r requirements.txt
	$(PY) -m compileall -q -j 0 "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

fmus: $(FMU_FILES) $(FMU3_FILES)

# Each FMU depends on the exporter and on the Modelica files its class was built from
# (listed by the exporter in a .d file), so only what changed is rebuilt.
$(FMU_DIR)/%.fmu: $(EXPORTER) $(VENV)/.installed
	@mkdir -p $(FMU_DIR)
	$(PY) -m fmus build $(call package_of,$*) $(call class_of,$*) -o $@ --depfile $(FMU_DIR)/$*.d

$(FMU3_DIR)/%.fmu: $(EXPORTER) $(VENV)/.installed
	@mkdir -p $(FMU3_DIR)
	$(PY) -m fmus build $(call package_of,$*) $(call class_of,$*) -o $@ --depfile $(FMU3_DIR)/$*.d \
	  --fmi 3

-include $(wildcard $(FMU_DIR)/*.d $(FMU3_DIR)/*.d)

loop: $(LOOP_LIB) $(SHIM_LIB) $(CSV_LIB)
$(CSV_LIB): cosim/csvformat.c
	@mkdir -p $(dir $@)
	$(CC) $(LOOP_FLAGS) -o $@ $< -lm
$(SHIM_LIB): cosim/fmi3_shim.c
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -O2 -fPIC -shared -Wall -Wextra -pedantic -Werror -o $@ $<
$(LOOP_LIB): cosim/loop.c fmus/runtime/fmi2/fmi2FunctionTypes.h fmus/runtime/fmi2/fmi2TypesPlatform.h
	@mkdir -p $(dir $@)
	$(CC) $(LOOP_FLAGS) -I fmus/runtime/fmi2 -o $@ cosim/loop.c -lm

run: fmus loop
	$(PY) cosim/run.py --compare

# Every system of cosim/data/systems.toml as an SSP 1.0 archive (speed-control scenario, 10 ms):
# build/ssp with the FMI 2.0 FMUs, build/ssp3 with their FMI 3.0 twins.
ssp: fmus
	$(PY) -m cosim.ssp export --all -o build/ssp
	$(PY) -m cosim.ssp export --all -o build/ssp3 --fmu-dir $(FMU3_DIR)

# FMUs from another producer (PythonFMU) for swapping in: build/foreign/PyEngine.fmu with our
# port names, SupplierEngine.fmu with its own names and units (tests/foreign_fmus/).
FOREIGN := tests/foreign_fmus
foreign-fmus: $(VENV)/.installed
	@mkdir -p build/foreign
	cd $(FOREIGN) && for m in PyEngine SupplierEngine; do \
	  $(abspath $(PY)) -m pythonfmu build -f $$m.py -d $(abspath build/foreign) engine_map.py engine_slave.py || exit 1; done

# fmi-sim (crates.io, pinned), a second FMI 2.0 and 3.0 importer for tests/test_fmi_sim.py.
# Building it takes 15-20 min on two cores (it compiles arrow), so it is kept outside the
# working tree, in the user's cache, one folder per version (FMI_SIM_ROOT= puts it elsewhere):
# a fresh clone finds it there; a fresh machine builds it once.  Its bindgen needs libclang:
# the PyPI wheel's, put beside it (the C headers it lacks are the compiler's).
FMI_SIM_VERSION := 0.7.0
FMI_SIM_ROOT ?= $(or $(XDG_CACHE_HOME),$(HOME)/.cache)/hmmwv/fmi-sim-$(FMI_SIM_VERSION)
FMI_SIM := $(FMI_SIM_ROOT)/bin/fmi-sim
fmi-sim: $(FMI_SIM)
fmi-sim-path:
	@echo $(FMI_SIM)
$(FMI_SIM): | $(VENV)/.installed
	$(PY) -m pip install --quiet --disable-pip-version-check --target $(FMI_SIM_ROOT)/libclang \
	  libclang==18.1.1
	LIBCLANG_PATH=$(FMI_SIM_ROOT)/libclang/clang/native \
	  BINDGEN_EXTRA_CLANG_ARGS="-isystem $$($(CC) -print-file-name=include)" \
	  cargo install fmi-sim --version $(FMI_SIM_VERSION) --locked --root $(FMI_SIM_ROOT) \
	  --target-dir $(FMI_SIM_ROOT)/target

# The paper's full-throttle verification test (Figure 13) on the whole-vehicle FMUs.
verify: fmus loop
	$(PY) -m cosim.verification

# Co-simulation against the monolithic reference for macro steps 0.001 ... 0.5 s, with the
# inputs held (speed-control-step-study/) and extrapolated linearly (-step-study-linear/): the
# coupling error's order, 1 and 2, side by side.
study: fmus loop
	$(PY) cosim/run.py --study steps
	$(PY) cosim/run.py --study steps --extrapolation linear

# AT vs CVT on the standard drive cycles: 4 cycles x 2 vehicle sets x lock-up off/on x AT/CVT.
cycles: fmus loop
	$(PY) -m cosim.cycle_table

# The example parameter study (studies/where-cvt-wins.toml) on a local Dask cluster, one
# worker per core: results/sweeps/where-cvt-wins/.  STUDY=studies/where-cvt-wins-udds.toml
# runs the same grid on the UDDS drive cycle (longer: see docs/sweeps.md); FMI=3 with the FMI
# 3.0 FMUs of build/fmus3 (the same rows; other case keys).
STUDY ?= studies/where-cvt-wins.toml
sweep: fmus loop
	$(PY) -m cosim.sweep $(STUDY) --fmu-dir $(if $(filter 3,$(FMI)),$(FMU3_DIR),$(FMU_DIR))

# The MSL conformance survey: every example of ../shared/msl/reference-results-4.1.0 exported
# (FMUs in build/msl/), run in CS and ME at its reference's settings and compared with
# csv-compare's tube: results/msl/ (msl.md, msl.csv, plots/, logs/); docs/msl.md.  Each build
# gives rumoca only the part of the MSL the example can reach (fmus/frontend/libraries.py): 5-20 s and
# about 200 MB a build.  One example at a time by default (the machine is shared); MSL_JOBS=N
# runs N at once.
MSL_JOBS ?= 1
msl: $(VENV)/.installed
	$(PY) -m conformance.msl --jobs $(MSL_JOBS) --fmu-dir build/msl -o results/msl

lint: venv
	$(VENV)/bin/ruff check .

# Every test, on every core (what CI runs); `make check` leaves out the slow tier (pyproject.toml).
# Bytecode is written (__pycache__, ignored by git) even where PYTHONDONTWRITEBYTECODE is set, so
# that pytest keeps its rewritten test modules instead of rewriting them in every worker.
PYTEST := env -u PYTHONDONTWRITEBYTECODE $(PY) -m pytest -q -n auto --dist loadgroup --durations=15
test: lint fmus loop
	$(PYTEST) tests

check: lint fmus loop
	$(PYTEST) -m "not slow" tests

bench: fmus loop
	$(PY) -m benchmarks

# The documentation site (mkdocs.yml, docs/) into build/docs; --strict makes a broken link or
# anchor between the pages an error (tests/test_docs.py runs the same build in make test).
docs: venv
	$(VENV)/bin/mkdocs build --strict

clean:
	rm -rf build
	find results -mindepth 1 -maxdepth 1 ! -name README.md -exec rm -rf {} +
