#!/usr/bin/env bash
# Quick-start command 2: set up .venv, then run the whole test suite.
# Without arguments it first runs ruff check, ruff format --check and mypy; extra arguments
# go to pytest alone (e.g. `bash scripts/test.sh -m "not slow"`).
# pytest's exit code 5 (no tests collected) is treated as a failure.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup_venv.sh
# Headless Chromium for the browser tests; without it they skip (and fail under CI).
bash scripts/install_browser.sh || true

# Notebooks and plots must never try to open a window.
export MPLBACKEND="${MPLBACKEND:-Agg}"

# Lint, format and types first: quick, and a failure says exactly what to fix.
if [[ $# -eq 0 ]]; then
    echo "[test.sh] ruff check, ruff format --check, mypy"
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
    .venv/bin/mypy -p rotto_dyn -p ballistic -p walking
fi

# Two worker processes (pytest-xdist; PYTEST_WORKERS to change). --dist=loadgroup: each test
# file is one xdist group (tests/conftest.py), run by one worker so that its cached runs are
# computed once, as under --dist=loadfile; files that share a session fixture name one group
# (tests/conftest.py: ROTTO_ROCKING, FRONTAL_RUNS).
rc=0
.venv/bin/python -m pytest -q --timeout=600 --durations=30 \
    --numprocesses="${PYTEST_WORKERS:-2}" --dist=loadgroup "$@" || rc=$?

if [[ $rc -eq 5 ]]; then
    echo "test.sh: pytest collected no tests (exit 5); treating this as a failure" >&2
    exit 1
fi
exit "$rc"
