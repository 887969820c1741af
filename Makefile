# Two entry points: `make demo` (the main job) and `make test` (fresh environment + pytest).
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYTHONHASHSEED := 0

.PHONY: demo test env system-deps lint bench clean

# Debian packages the project needs: libusb for open3d, chromium for the HTML report test.
system-deps:
	@if [ "$$(id -u)" = "0" ] && ! dpkg -s libusb-1.0-0 >/dev/null 2>&1; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0; fi

$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -c constraints.txt -e ".[dev]"
	@touch $(STAMP)

env: system-deps $(STAMP)

test: env
	$(PY) -m pytest -q

lint: env
	$(VENV)/bin/ruff check .

demo: env
	$(VENV)/bin/graspprim demo --out demo_out

bench: env
	$(PY) bench/sim_speed.py

clean:
	rm -rf $(VENV) demo_out .pytest_cache
