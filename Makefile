# The two commands of the README: `make run` and `make test`. Both set up from nothing.
#
# Set-up, all of it here: a venv with the project and its tested versions (constraints.txt),
# and the system tools from Debian (apt-get, when running as root where apt exists). A tool
# that cannot be installed (no root, no apt) is not a make error: the checks it feeds are
# skipped, each with one line naming the tool and the command that installs it, and the last
# line of `make test` lists every skip.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
FW     := build/firmware
JOBS   ?= $(shell nproc 2>/dev/null || echo 2)
SKIPS  := build/skips.txt

# Python writes the bytecode of what it imports (the venv's packages and ours) on first use and
# reads it afterwards. With PYTHONDONTWRITEBYTECODE set (as in some CI and container
# environments) every process would compile numpy, scipy, matplotlib, ... from source at each
# start: pytest's collection took 20.8 s of CPU instead of 8.8 s, an import of matplotlib.pyplot
# 3.4 s instead of 1.3 s. The install byte-compiles nothing (--no-compile, below).
unexport PYTHONDONTWRITEBYTECODE

# command:debian-package[,package...]: what `make tools` installs when the command is missing
TOOLS := \
  cmake:cmake \
  cppcheck:cppcheck \
  arm-none-eabi-gcc:gcc-arm-none-eabi,libnewlib-arm-none-eabi \
  qemu-system-arm:qemu-system-arm \
  linux.uml:user-mode-linux \
  insmod:kmod \
  candump:can-utils \
  unshare:util-linux \
  ip:iproute2 \
  valgrind:valgrind \
  chromium:chromium \
  clang:clang,libclang-rt-14-dev

.PHONY: setup tools run test lint firmware firmware-build firmware-host check-generated pytest bench fuzz \
        summary clean mavproxy-venv reliability soak

# --no-compile: pip byte-compiles nothing (every file of numpy, scipy, matplotlib, ... took
# about half of the install's CPU); Python compiles what is imported, once, on first use
$(STAMP): pyproject.toml constraints.txt protocol/generated/mavlink_tork.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile -c constraints.txt -e '.[dev]'
	$(PY) -m hil.dialect  # the tork dialect where pymavlink's tools find it (--dialect tork)
	@touch $(STAMP)

setup: $(STAMP) tools

## tools: the system tools from Debian; what cannot be installed is written to build/skips.txt
tools:
	@mkdir -p build; : > $(SKIPS)
	@missing=""; \
	for t in $(TOOLS); do cmd=$${t%%:*}; pk=$${t#*:}; \
	  command -v $$cmd >/dev/null 2>&1 || missing="$$missing $$(echo $$pk | tr , ' ')"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "tools: apt-get install$$missing"; \
	    export DEBIAN_FRONTEND=noninteractive; \
	    { apt-get update -qq && apt-get install -y -qq --no-install-recommends $$missing \
	      >build/apt.log 2>&1; } || echo "tools: apt-get failed (build/apt.log)"; \
	  else echo "tools: not root or no apt-get: not installing$$missing"; fi; \
	fi; \
	for t in $(TOOLS); do cmd=$${t%%:*}; pk=$${t#*:}; \
	  command -v $$cmd >/dev/null 2>&1 || \
	    echo "$$cmd (apt-get install $$(echo $$pk | tr , ' '))" >> $(SKIPS); \
	done; \
	if [ -s $(SKIPS) ]; then sed 's/^/tools: missing, its checks are skipped: /' $(SKIPS); fi

## run: the main job: Table 7.2 flown by plant-server and autopilot across processes
run: setup firmware-host
	$(VENV)/bin/hil reproduce --no-doc
	$(VENV)/bin/hil run hil/scenarios/table_7_2.toml --transport auto --out runs/table_7_2

## test: lint, the firmware builds, generated files and MAVProxy's venv side by side (their
## output grouped per step), then every Python test (the firmware's ctest and cppcheck among
## them: tests/test_firmware_build.py), then the skip summary
test: setup
	@$(MAKE) --no-print-directory --output-sync=target -j 4 lint firmware-build check-generated \
	  mavproxy-venv
	@$(MAKE) --no-print-directory pytest summary

lint: setup
	$(VENV)/bin/ruff check .

## firmware-host: the C build for this machine only (what run and bench need)
firmware-host: setup
	cmake -S firmware_c -B $(FW)/host -DCMAKE_BUILD_TYPE=Release
	cmake --build $(FW)/host -j $(JOBS)

## firmware-build: every firmware tree built, no test run: for the host each of double, float
## and Q16.16 (-Werror), the same under ASan+UBSan, then the Cortex-M4 builds and their size and
## stack report (skipped, saying so, when arm-none-eabi-gcc is missing). `make test` builds
## these and leaves ctest and cppcheck to tests/test_firmware_build.py (they ran twice before).
firmware-build: setup
	cmake -S firmware_c -B $(FW)/host -DCMAKE_BUILD_TYPE=Release
	cmake --build $(FW)/host -j $(JOBS)
	cmake -S firmware_c -B $(FW)/sanitize -DCMAKE_BUILD_TYPE=Release -DAP_SANITIZE=ON
	cmake --build $(FW)/sanitize -j $(JOBS)
	@if command -v arm-none-eabi-gcc >/dev/null 2>&1; then \
	  cmake -S firmware_c -B $(FW)/arm -DCMAKE_BUILD_TYPE=Release \
	    -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake && \
	  cmake --build $(FW)/arm -j $(JOBS) && \
	  $(PY) firmware_c/tools/target_report.py --json $(FW)/arm/report.json; \
	else echo "firmware: arm-none-eabi-gcc missing: Cortex-M4 builds skipped" \
	  "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)"; fi

## firmware: firmware_c/ built (firmware-build), ctest on the host trees (plain and under
## ASan+UBSan), cppcheck with MISRA on each variant side by side (skipped, saying so, when
## cppcheck is missing)
firmware: firmware-build
	ctest --test-dir $(FW)/host --output-on-failure -j $(JOBS)
	ctest --test-dir $(FW)/sanitize --output-on-failure -j $(JOBS)
	@if command -v cppcheck >/dev/null 2>&1; then \
	  cmake -S firmware_c -B $(FW)/host >/dev/null && \
	  cmake --build $(FW)/host --target cppcheck -j $(JOBS); \
	else echo "firmware: cppcheck missing: static analysis skipped (apt-get install cppcheck)"; fi

## check-generated: every committed generated file regenerated into a temporary folder and
## compared (design model, C defaults, golden vectors, docs tables, protocol/generated)
check-generated: setup
	$(PY) -m hil.generated --check

## pytest: two passes. Every test that does not need an idle machine runs on PYTEST_JOBS
## workers (pytest-xdist; the socketcan tests stay together on one worker, which boots the
## vcan guest once); then the tests marked `serial` (wall-clock bounds, real time) one at a time.
## Each pass prints its 10 slowest tests and writes its skips for `summary`.
## --no-loadscope-reorder: xdist hands the groups out in the order tests/conftest.py sorts
## them (the longest first); by default it re-sorts them by their number of tests, which put
## the long groups of few tests (the vcan guest, the generated checks) at the end of the pass.
## PYTEST_JOBS: one worker more than cores: the pass has real-time tests, browsers, QEMU and
## the vcan guest that wait on the clock or on each other, and a third worker uses that CPU (in a
## clean clone on this 2-core machine the parallel pass took 481 s with 2 workers, 403 s with 3)
PYTEST_JOBS ?= $(shell echo $$(( $(JOBS) + 1 )))
PYTEST_DURATIONS ?= 10
pytest: setup mavproxy-venv
	TORK_PYTEST_SKIPS=build/pytest-skips.txt \
	  $(PY) -m pytest -q -n $(PYTEST_JOBS) --dist loadgroup --no-loadscope-reorder -m "not serial" \
	  --durations=$(PYTEST_DURATIONS)
	TORK_PYTEST_SKIPS=build/pytest-skips-serial.txt \
	  $(PY) -m pytest -q -m serial --durations=$(PYTEST_DURATIONS)

## summary: one line naming every skip of this `make test` (tools and pytest)
summary:
	@$(PY) -m hil.skips $(SKIPS) build/pytest-skips.txt build/pytest-skips-serial.txt

## mavproxy-venv: MAVProxy (a real ground station) in a venv of its own, for tests/test_gcs_mavproxy.py
MAVPROXY_VENV := build/mavproxy-venv
mavproxy-venv: $(MAVPROXY_VENV)/bin/mavproxy.py
$(MAVPROXY_VENV)/bin/mavproxy.py:
	@mkdir -p build; { $(PYTHON) -m venv $(MAVPROXY_VENV) && $(MAVPROXY_VENV)/bin/pip install --quiet --no-compile \
	    MAVProxy==1.8.75 pymavlink==2.4.50 >build/mavproxy-install.log 2>&1; } || \
	  { rm -rf $(MAVPROXY_VENV); echo "mavproxy-venv: not installable" \
	    "(build/mavproxy-install.log): the MAVProxy tests skip"; }

## fuzz: libFuzzer with ASan/UBSan on the C decoders and ap_step, 10^6 executions each
## (firmware_c/fuzz/run.py; make test runs a two-second smoke of each in tests/test_fuzz.py)
fuzz: setup
	$(PY) firmware_c/fuzz/run.py --runs 1000000

## reliability: the issue 14 campaign in one table (hil/reliability.py: decoders, libFuzzer
## 10^6 each, the hostile-input, fault, kill and run-folder tests, a 1 h soak; <= 20 min);
## make test runs each probe's tests, and tests/test_reliability.py the runner
reliability: setup
	$(PY) -m hil.reliability --out runs/reliability

## soak: a 10 h simulated mission over MAVLink in lockstep, memory of every process sampled
## (hil/soak.py; about 30 min of wall time): runs/soak/memory.png, soak.json. (Since protocol
## version 2 the wire carries 48 h and more: the 10 h scenario is no longer refused at load.)
soak: setup
	$(PY) -m hil.soak --duration-s 36000 --out runs/soak

## bench: speed and memory targets (measured, never asserted in tests); BASELINE=REV times REV beside
bench: setup firmware-host
	$(VENV)/bin/hil bench $(if $(BASELINE),--baseline $(BASELINE))

clean:
	rm -rf build runs .pytest_cache .ruff_cache
