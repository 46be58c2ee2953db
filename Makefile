# Every target sets up what it needs: a virtual environment in .venv with the project
# installed (editable) and its test and hardware dependencies.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: test figures bench sim verilog clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

test: $(STAMP)
	$(PY) -m pytest

figures: $(STAMP)
	$(PY) -m model figures --out build/figures

bench: $(STAMP)
	$(PY) benchmarks/model_speed.py

verilog: $(STAMP)
	$(PY) -m hdl.generate --out build/verilog --lint

sim: $(STAMP)
	@echo "make sim: the cocotb cosimulation is not built yet (issue 4); see README" >&2
	@exit 2

clean:
	rm -rf build
