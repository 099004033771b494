# Every user-facing target bootstraps .venv from requirements.lock (exact versions) first.
PYTHON ?= python3
# Bytecode caches on, whatever the environment says: with PYTHONDONTWRITEBYTECODE=1 (set on the machines
# this project runs on) every process compiles the package's source anew and pytest rewrites every test
# module in each worker (collection alone: 12 s -> 6 s of CPU; each CLI process ~0.5 s). The caches are
# __pycache__/ folders (git-ignored); a stale one is detected by its source's time stamp and not used.
unexport PYTHONDONTWRITEBYTECODE
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: figures test audit proofs bench clean venv

venv: $(STAMP)

# The distributions `python -m paper_repro.warmup` loads (the library's numerical core; python-control
# is only found there, paper_repro/lazy.py): installed first, so that the kernels compile while pip
# installs the rest (tests/test_kernels.py checks the list against what the warmup loads, and that
# the lock pins each of them).
WARMUP_DEPS := control llvmlite mpmath numba numpy scipy sympy tomli_w tqdm

# Rebuilt when missing or older than the lock or pyproject, once per machine.
# - The venv is made without pip, and the caller's pip (pip >= 22.3: --python) installs the newest
#   pip into it: 2.5 s, where ensurepip's old pip and its upgrade took 7 s. Without a usable pip of
#   the caller's, ensurepip and the upgrade. The upgraded pip installs the lock in half the time.
# - --no-compile: pip would byte-compile every installed module (sympy's, scipy's and matplotlib's
#   tests among them: 11 of its 23 s); the imports compile what they use, once, into __pycache__/.
# - WARMUP_DEPS at the lock's versions, then the numba kernels compiled into their cache
#   (paper_repro/warmup.py, two processes at once; `python -m` here imports the package from this
#   folder) while the rest of the lock and then the package (editable) install beside them at a
#   lower priority (pip: one core, mostly while the warmup leaves one idle). Should the warmup need
#   a distribution of the rest, it fails and runs again once all are installed.
$(STAMP): requirements.lock pyproject.toml
	@$(PY) -m pip --version >/dev/null 2>&1 || { $(PYTHON) -m venv --without-pip $(VENV) && \
		{ $(PYTHON) -m pip --python $(PY) install --quiet --upgrade pip 2>/dev/null || \
		  { $(PY) -m ensurepip --default-pip && $(PY) -m pip install --quiet --upgrade pip; }; }; }
	$(PY) -m pip install --quiet --no-compile --no-deps -c requirements.lock $(WARMUP_DEPS)
	nice -n 10 sh -c '$(PY) -m pip install --quiet --no-compile -r requirements.lock && \
		$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .' & rest=$$!; \
		$(PY) -m paper_repro.warmup; warm=$$?; wait $$rest || exit 1; \
		test $$warm -eq 0 || $(PY) -m paper_repro.warmup
	@touch $(STAMP)

figures: $(STAMP)
	MPLBACKEND=Agg $(PY) -m paper_repro.cli figures --outdir figures --audit-markdown AUDIT.md --readme README.md

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -q -n auto

audit: $(STAMP)
	$(PY) -m paper_repro.cli audit --json figures/audit.json --markdown AUDIT.md --readme README.md

proofs: $(STAMP)
	@set -e; for f in proofs/[!_]*.py; do m=$$(basename $$f .py); echo "== $$m"; \
		$(PY) -m paper_repro.proofs.$$m; done

bench: $(STAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
