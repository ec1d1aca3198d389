# Two commands on a fresh clone: `make demo` runs the main job, `make test` runs the suite.
# Both install from constraints.txt, the versions the suite was last run with; `make lock` refreshes it.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# torch is pinned to the CPU build this machine ships; a bare `torch` would pull a CUDA build.
TORCH  := torch==2.13.0

.PHONY: demo test timings setup lock clean

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt Makefile scripts/system_packages.sh
	bash scripts/system_packages.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt "$(TORCH)"
	# opencv-contrib-python-headless replaces opencv-python-headless: the two must not be installed together
	$(PY) -m pip uninstall --quiet -y opencv-python-headless opencv-python 2>/dev/null || true
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,ray]"
	touch $(STAMP)

# Resolve the newest versions the dependencies allow in a scratch venv and write them to constraints.txt.
lock:
	rm -rf .lock-venv
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet --upgrade pip
	.lock-venv/bin/python -m pip install --quiet "$(TORCH)"
	.lock-venv/bin/python -m pip install --quiet -e ".[test,ray]"
	{ echo "# Versions installed by make (pip constraints). Refresh with: make lock"; \
	  .lock-venv/bin/python -m pip freeze --exclude-editable; } > constraints.txt.tmp
	mv constraints.txt.tmp constraints.txt
	rm -rf .lock-venv

demo: $(STAMP)
	$(VENV)/bin/cqp-env demo

test: $(STAMP)
	$(PY) -m pytest -n 2 -q

# The timing suite (benchmarks/timings/, pytest-benchmark in this venv: it never builds an environment), its
# results stored in docs/results/timings.json with the load beside every figure, and their page written from them.
timings: $(STAMP)
	$(PY) -m pytest benchmarks/timings -p no:xdist -p no:cacheprovider -q --benchmark-only \
	  --benchmark-json=docs/results/timings.json
	$(PY) benchmarks/timings/page.py docs/results/timings.json

clean:
	rm -rf $(VENV) .pytest_cache
