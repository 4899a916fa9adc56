# navbench: `make paper` reproduces the paper's tables, `make test` runs the tests.
# Every target builds its own virtual environment first; nothing else is needed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup test paper bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest -q

paper: $(STAMP)
	$(BIN)/navbench simulate configs/paper/base.yaml --out runs/paper/simulate

bench: $(STAMP)
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) runs/*/ .pytest_cache
