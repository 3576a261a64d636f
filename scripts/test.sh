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

# Two worker processes (pytest-xdist; PYTEST_WORKERS to change), each test file in one of
# them so that a file's cached runs are computed once: on the 2-core CI machine the
# suite takes about 60 % of its serial time.
rc=0
.venv/bin/python -m pytest -q --timeout=600 --durations=30 \
    --numprocesses="${PYTEST_WORKERS:-2}" --dist=loadfile "$@" || rc=$?

if [[ $rc -eq 5 ]]; then
    echo "test.sh: pytest collected no tests (exit 5); treating this as a failure" >&2
    exit 1
fi
exit "$rc"
