# navbench: `make paper` reproduces the paper's tables, `make test` runs the tests.
# Every target builds its own virtual environment first; nothing else is needed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup mcap-js lint test test-unit paper paper-timing sweeps hypotheses real real-akit real-akit-runs bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	$(BIN)/python -m navbench.native.build
	touch $(STAMP)

# The reference TypeScript MCAP reader (@mcap/core's McapIndexedReader, the Foxglove app's) that
# tests/test_logs.py opens the logs with, from tests/mcap_js/package-lock.json, where node and npm
# are on PATH and it is not yet installed; the test skips without it. An install that fails
# (offline) is a one-line note, not a failed make.
MCAP_JS := tests/mcap_js
mcap-js:
	@if ! command -v node >/dev/null || ! command -v npm >/dev/null; then \
	  echo "note: no node/npm on PATH: the indexed MCAP reader's test is skipped"; \
	elif [ ! $(MCAP_JS)/node_modules/.package-lock.json -nt $(MCAP_JS)/package-lock.json ] && \
	  ! npm ci --prefix $(MCAP_JS) --prefer-offline --no-audit --no-fund --loglevel=error --fetch-retries=1 >/dev/null 2>&1; then \
	  echo "note: npm ci --prefix $(MCAP_JS) failed (offline?): the indexed MCAP reader's test is skipped"; \
	fi

# The suite on TEST_WORKERS processes (pytest-xdist; default: the cores, at most 4: a worker holds
# some 3 GB of compiled loops), each test file on one worker (its module fixtures run once).
TEST_WORKERS ?= $(shell $(PYTHON) -c 'import os; print(min(4, len(os.sched_getaffinity(0))))')
test: $(STAMP) mcap-js lint
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

# The unit tests alone, without the lint: the suite less the tests that start a process (mark
# `subprocess`) or a dask cluster (`cluster`), marks set on each test from its source
# (tests/conftest.py, tests/layout.py).
test-unit: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not subprocess and not cluster"

# ruff's checks of pyproject.toml ([tool.ruff]) and its formatter on the package, the tests and the benches.
lint: $(STAMP)
	$(BIN)/python -m ruff check --no-cache navbench tests bench
	$(BIN)/python -m ruff format --check --no-cache navbench tests bench

# Tables 2 and 3 (10 Monte Carlo runs each; table3's CKF row is table2's SINS/BD/DVL row, run
# once) and Figures 4-6 under runs/paper/, then how far they are from the golden numbers
# (tests/golden/paper.json, docs/performance.md; exit 1 beyond 1e-6 m). WORKERS=N sets the worker
# processes (default: cores). Rerunning skips the complete runs.
WORKERS ?=
PAPER := runs/paper
paper: $(STAMP)
	@mkdir -p $(PAPER) && $(BIN)/python -c "import time; print(time.time())" > $(PAPER)/.started
	$(BIN)/navbench run configs/paper/table2.yaml configs/paper/table3.yaml --out $(PAPER) $(if $(WORKERS),--workers $(WORKERS))
	for t in table2 table3; do \
	  $(BIN)/navbench table $(PAPER)/$$t --format md > $(PAPER)/$$t.md && \
	  $(BIN)/navbench table $(PAPER)/$$t --format csv > $(PAPER)/$$t.csv && \
	  $(BIN)/navbench table $(PAPER)/$$t --format latex > $(PAPER)/$$t.tex && \
	  $(BIN)/navbench table $(PAPER)/$$t --format md --consistency > $(PAPER)/$$t-consistency.md && \
	  $(BIN)/navbench plot $(PAPER)/$$t --out $(PAPER)/$$t/figures --consistency || exit 1; \
	done
	for ext in png svg; do \
	  cp $(PAPER)/table2/figures/track.$$ext $(PAPER)/figure4.$$ext && \
	  cp $(PAPER)/table2/figures/errors.$$ext $(PAPER)/figure5.$$ext && \
	  cp $(PAPER)/table3/figures/errors.$$ext $(PAPER)/figure6.$$ext || exit 1; \
	done
	@$(MAKE) --no-print-directory paper-timing PAPER=$(PAPER)
	@echo "Tables: $(PAPER)/table2.md $(PAPER)/table3.md (.csv, .tex; -consistency.md: NEES and NIS); figures: $(PAPER)/figure4-6.png (.svg)"
	$(BIN)/navbench golden $(PAPER)/table2 $(PAPER)/table3 --against tests/golden/paper.json

# The wall time of `make paper` into PAPER/make_paper.json, only when this make did a run
# (a metrics.json newer than PAPER/.started): a rerun that found every run complete keeps the
# timing of the one that did the work.
paper-timing:
	@if find $(PAPER) -name metrics.json -newer $(PAPER)/.started | grep -q .; then \
	  $(PYTHON) -c "import json, time; t0 = float(open('$(PAPER)/.started').read()); \
	  json.dump({'wall_s': round(time.time() - t0, 1), 'date': time.strftime('%Y-%m-%d %H:%M')}, open('$(PAPER)/make_paper.json', 'w'))"; \
	else echo "$(PAPER)/make_paper.json kept: every run was complete, nothing was timed"; fi

# The sweeps of configs/sweeps/ (short runs by default): a table and figures each under runs/sweeps/.
# $(call run_and_report,CONFIGS,OUT): run the configs into OUT, then a table (.md) and figures
# for each experiment folder under OUT.
define run_and_report
	$(BIN)/navbench run $(1) --out $(2) $(if $(WORKERS),--workers $(WORKERS))
	for d in $(2)/*/; do \
	  $(BIN)/navbench table $$d --format md > $${d%/}.md && $(BIN)/navbench plot $$d || exit 1; \
	done
endef

SWEEPS := $(wildcard configs/sweeps/*.yaml)
sweeps: $(STAMP)
	$(call run_and_report,$(SWEEPS),runs/sweeps)

# The experiments of configs/paper/hypotheses/ that explain the paper's magnitudes (README,
# "What it takes to get the paper's numbers"): full 10,800 s runs, 3 Monte Carlo runs per point,
# no playback logs; a table (.md) and figures each under runs/hypotheses/. Rerunning skips the
# complete runs.
HYPOTHESES := $(wildcard configs/paper/hypotheses/*.yaml)
hypotheses: $(STAMP)
	$(call run_and_report,$(HYPOTHESES),runs/hypotheses)

# Recorded data (docs/real-data.md): the HGuide n380 car drive of the onavdata package (pip, 0.2.5;
# no licence stated, so downloaded here, never committed), imported as a recording under
# data/real/, then configs/real/n380_car*.yaml run into runs/real/ with a table and figures; then
# real-akit (below).
REAL := data/real
ONAVDATA_DRIVE := $(REAL)/onavdata-0.2.5/onavdata/data/HGuide n380/2021-04-27C-car-hill-drive
real: $(STAMP)
	@test -d "$(ONAVDATA_DRIVE)" || { $(BIN)/pip download --quiet --no-deps onavdata==0.2.5 -d $(REAL)/wheels && \
	  $(BIN)/python -m zipfile -e $(REAL)/wheels/onavdata-0.2.5-py3-none-any.whl $(REAL)/onavdata-0.2.5; }
	@test -f $(REAL)/n380-car/recording.yaml || $(BIN)/navbench import onavdata "$(ONAVDATA_DRIVE)" --out $(REAL)/n380-car
	$(call run_and_report,configs/real/n380_car.yaml configs/real/n380_car_outages.yaml,runs/real)
	@$(MAKE) --no-print-directory real-akit

# The A-KIT AUV logs (docs/real-data.md, "A-KIT"; no licence, so fetched here, never committed):
# a blob-less bare clone of github.com/ansfl/A-KIT, from which each trajectory's IMU of bfab8a0 (the
# only IMU version there is) and GT and DVL of 42af1b1 (the corrected ones) are extracted and
# imported into data/real/akit-trajN, then configs/real/akit_dvl.yaml (the logs replayed) and
# akit_track.yaml (the paper's sensors simulated along the tracks) run into runs/real/ with a
# table and figures. Offline with a trajectory not yet imported, one line says the source is out
# of reach and nothing is run.
AKIT_GIT := $(REAL)/A-KIT.git
real-akit: $(STAMP)
	@missing=$$(for n in 1 2 3 4 5 6 7 8 9 10 11 12 13; do test -f $(REAL)/akit-traj$$n/recording.yaml || echo $$n; done); \
	if [ -n "$$missing" ] && [ ! -d $(AKIT_GIT) ] && \
	  ! git clone --quiet --bare --filter=blob:none https://github.com/ansfl/A-KIT $(AKIT_GIT) 2>/dev/null; then \
	  rm -rf $(AKIT_GIT); echo "note: git clone https://github.com/ansfl/A-KIT failed: the A-KIT source is out of reach, nothing imported"; \
	else \
	  for n in $$missing; do \
	    d=$(REAL)/akit-src/Trajectory$$n; mkdir -p $$d && \
	    git -C $(AKIT_GIT) show bfab8a0:Data/Trajectory$$n/IMU_trajectory$$n.csv > $$d/IMU_trajectory$$n.csv && \
	    git -C $(AKIT_GIT) show 42af1b1:Data/Trajectory$$n/GT_trajectory$$n.csv > $$d/GT_trajectory$$n.csv && \
	    git -C $(AKIT_GIT) show 42af1b1:Data/Trajectory$$n/DVL_trajectory$$n.csv > $$d/DVL_trajectory$$n.csv && \
	    $(BIN)/navbench import akit $$d --out $(REAL)/akit-traj$$n || exit 1; \
	  done && $(MAKE) --no-print-directory real-akit-runs; \
	fi

real-akit-runs:
	$(call run_and_report,configs/real/akit_dvl.yaml configs/real/akit_track.yaml,runs/real)

bench: $(STAMP)
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) runs/*/ .pytest_cache $(MCAP_JS)/node_modules
