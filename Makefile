# rovertwin: `make run` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SCENARIO ?= path1

.PHONY: venv system-deps run mission test lint bench terrain screenshots clean

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; sys.exit("Python >= 3.11 is needed" if sys.version_info < (3, 11) else 0)'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

# OSMesa lets MuJoCo render the mission video without a display (Debian: libosmesa6);
# Chromium runs the browser tests (Debian: chromium; Playwright drives it, nothing is downloaded).
SYSTEM_PACKAGES := libosmesa6 chromium
system-deps:
	@missing=""; \
	ldconfig -p 2>/dev/null | grep -q libOSMesa || missing="$$missing libosmesa6"; \
	[ -x /usr/bin/chromium ] || missing="$$missing chromium"; \
	if [ -z "$$missing" ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	else echo "note: install$$missing (Debian: sudo apt-get install$$missing):" \
		"OSMesa for mission videos, Chromium for the browser tests"; fi

# The twin served in real time (REST API; Ctrl-C stops it).
run: $(STAMP) system-deps
	$(BIN)/rovertwin serve $(SCENARIO)

# The whole mission headless, as fast as possible, with its report and video.
mission: $(STAMP) system-deps
	$(BIN)/rovertwin run $(SCENARIO) --report reports/$(SCENARIO)

lint: $(STAMP)
	$(BIN)/ruff format --check .
	$(BIN)/ruff check .
	$(BIN)/mypy

test: lint
	$(BIN)/pytest

bench: $(STAMP)
	$(BIN)/python -m bench.headless_speed
	$(BIN)/python -m bench.pickup
	$(BIN)/python -m bench.api_load
	$(BIN)/python -m bench.streaming

# The README's pictures of the console and the 3D view (a real server and browser).
screenshots: $(STAMP) system-deps
	$(BIN)/python -m scripts.screenshots --out docs/images

terrain: $(STAMP)
	$(BIN)/python -m server.sim.mars_terrain --out scenarios/terrain/mars_yard.stl

clean:
	rm -rf $(VENV) reports .mypy_cache .ruff_cache .pytest_cache
