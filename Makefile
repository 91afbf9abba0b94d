# Two commands set everything up on a fresh machine: `make demo` and `make test`.
# The venv is rebuilt only when the lock file, the package metadata or the interfaces change.
PYTHON ?= python3.11
PIP_VERSION := 26.3
# `make test` workers (pytest-xdist; each test's ROS graph leases its own domain of 1-100, or of
# IDIOTYPIC_TEST_DOMAINS=START-END, test/conftest.py);
# auto = one per core, 0 = none. Tests marked `alone` (timing that needs the machine to itself)
# run after the others, one at a time.
TEST_WORKERS ?= auto
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
IFACE_STAMP := $(VENV)/.interfaces
IFACE_SRC := $(shell find src/idiotypic_interfaces src/vendor -type f 2>/dev/null)
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: setup demo test bench lint clean

# Byte-compiled once here, so no process compiles the package's sources on start-up (an
# editable install is not compiled by pip, and PYTHONDONTWRITEBYTECODE stops Python doing it).
setup: $(STAMP) $(IFACE_STAMP)
	@$(PY) -m compileall -q src/idiotypic_robot/idiotypic_robot

$(STAMP): requirements.lock requirements.in src/idiotypic_robot/setup.py src/idiotypic_robot/package.xml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check pip==$(PIP_VERSION)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements.in -c requirements.lock
	$(PY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e src/idiotypic_robot
	@test -x $(VENV)/bin/idiotypic || { echo "console scripts were not installed in $(VENV)/bin" >&2; exit 1; }
	@touch $@

$(IFACE_STAMP): $(STAMP) $(IFACE_SRC) scripts/build_interfaces.sh
	bash scripts/build_interfaces.sh $(VENV)
	@touch $@

demo: setup
	$(PY) -m idiotypic_robot.cli demo

test: setup
	$(PY) -m ruff check src test benchmarks
	$(VENV)/bin/lint-imports --config .importlinter
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not alone"
	$(PY) -m pytest -q -m alone

bench: setup
	$(PY) -m benchmarks

lint: setup
	$(PY) -m ruff check src test benchmarks
	$(VENV)/bin/lint-imports --config .importlinter

clean:
	rm -rf $(VENV) build
