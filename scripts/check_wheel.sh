#!/usr/bin/env bash
# The wheel a user installs works on its own: build it, install it into a scratch venv (not over the editable
# install, no system site-packages), check cqp_env is imported from that venv, then from another folder run
# `cqp-env demo --problems` and the README's gym snippet. Usage: scripts/check_wheel.sh [PYTHON]
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
PYTHON=${1:-python3}
SCRATCH=$(mktemp -d)
trap 'rm -rf "$SCRATCH"' EXIT
unset PYTHONPATH PYTHONDONTWRITEBYTECODE  # nothing from the clone on the path; byte-compiling on, as pip does for users

echo "== wheel: build"
rm -rf build cqp_env.egg-info  # setuptools' build folder keeps files deleted since; build from the tree as it is
"$PYTHON" -m pip wheel --quiet --no-deps --wheel-dir "$SCRATCH/dist" . 2>&1 | tee "$SCRATCH/build.log"
if grep -qi "warning" "$SCRATCH/build.log"; then echo "the wheel's build printed warnings" >&2; exit 1; fi
WHEEL=$(ls "$SCRATCH"/dist/cqp_env-*.whl)
echo "built $(basename "$WHEEL")"

echo "== wheel: install into a scratch venv"
"$PYTHON" -m venv "$SCRATCH/venv"
PY="$SCRATCH/venv/bin/python"
"$PY" -m pip install --quiet --upgrade pip
# the CPU torch first, as the Makefile does (a bare torch would pull a CUDA build of several GB)
"$PY" -m pip install --quiet -c constraints.txt "torch==2.13.0"
"$PY" -m pip install --quiet -c constraints.txt "$WHEEL"

mkdir "$SCRATCH/elsewhere"
cd "$SCRATCH/elsewhere"
"$PY" - "$SCRATCH/venv" <<'PYTHON'
import sys
from pathlib import Path

import cqp_env

where = Path(cqp_env.__file__).resolve()
assert Path(sys.argv[1]).resolve() in where.parents, f"cqp_env imported from {where}, not from the scratch venv"
print(f"cqp_env imported from {where}")
PYTHON
"$SCRATCH/venv/bin/cqp-env" --version

echo "== wheel: cqp-env demo --problems, from $PWD"
"$SCRATCH/venv/bin/cqp-env" demo --problems --out results/demo 2> "$SCRATCH/demo.err" || { cat "$SCRATCH/demo.err" >&2; exit 1; }

echo "== wheel: the README's gym snippet, from $PWD"
"$PY" - "$REPO/README.md" <<'PYTHON'
import re
import subprocess
import sys
from pathlib import Path

fences = re.findall(r"^```(\w*)\n(.*?)^```", Path(sys.argv[1]).read_text(), flags=re.S | re.M)
policy, snippet = [body for lang, body in fences if lang == "python"][:2]
Path("my_policy.py").write_text(policy)
done = subprocess.run([sys.executable, "-c", snippet], capture_output=True, text=True)
lines = done.stdout.splitlines()
print("\n".join(lines[:3] + ["…"] + lines[-2:]) if len(lines) > 6 else done.stdout)
if done.returncode:
    sys.exit(done.stderr)
PYTHON
echo "== wheel: ok"
