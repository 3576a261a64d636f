#!/usr/bin/env bash
# Create (or refresh) .venv with rotto installed editable, plus the dev tools.
# Idempotent: a second run with nothing changed does no network work beyond a quick check.
# Needs only bash, python3 (3.11+) with venv and pip, and PyPI.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PYTHON="${PYTHON:-python3}"
VENV="$ROOT/.venv"
STAMP="$VENV/.rotto-installed"

say() { printf '[setup_venv] %s\n' "$*"; }

if ! command -v "$PYTHON" >/dev/null 2>&1; then
    say "error: '$PYTHON' not found on PATH (need Python >= 3.11)" >&2
    exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
    say "error: $("$PYTHON" --version 2>&1) is too old; rotto needs Python >= 3.11" >&2
    exit 1
fi

# A venv whose interpreter is gone or broken (moved folder, removed Python) is rebuilt.
if [[ -d "$VENV" ]] && ! "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
    say "existing .venv is broken; recreating it"
    rm -rf "$VENV"
fi

if [[ ! -x "$VENV/bin/python" ]]; then
    say "creating .venv with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv "$VENV"
fi

# Skip the install when pyproject.toml has not changed since the last successful one.
want="$("$VENV/bin/python" -c 'import hashlib,sys; print(hashlib.sha256(open(sys.argv[1],"rb").read()).hexdigest())' pyproject.toml)"
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]] \
   && "$VENV/bin/python" -c 'import rotto_dyn, pinocchio' >/dev/null 2>&1; then
    say ".venv is up to date"
    exit 0
fi

export PIP_DISABLE_PIP_VERSION_CHECK=1
export PIP_NO_INPUT=1

# Some machines configure extra file:// indexes that do not exist; pip warns once per
# package about each. Drop just those lines; every other message (and pip's exit code,
# through pipefail) comes through.
pip_quiet() {
    "$VENV/bin/python" -m pip "$@" 2>&1 \
        | { grep -v "is ignored: it is neither a file nor a directory" || true; }
}

say "upgrading pip"
pip_quiet install --quiet --upgrade pip

say "installing rotto (editable) with dev extras; this can take a few minutes the first time"
pip_quiet install --quiet --progress-bar off -e ".[dev]"

"$VENV/bin/python" -c 'import rotto_dyn, pinocchio; print("[setup_venv] pinocchio", pinocchio.__version__)'
printf '%s\n' "$want" > "$STAMP"
say "done: $VENV"
