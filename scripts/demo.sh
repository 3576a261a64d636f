#!/usr/bin/env bash
# Quick-start command 1: set up .venv, then run the main job:
#   rotto models   -- the bundled models and their sizes
#   rotto check    -- every analytic-vs-Pinocchio comparison
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

bash scripts/setup_venv.sh

.venv/bin/rotto models
.venv/bin/rotto check
.venv/bin/rotto demo -o rotto-demo
