# Thin wrappers: each target only needs bash and python3 (see scripts/).
.PHONY: venv demo test lint bench urdf

VENV_PY := .venv/bin/python

venv:
	bash scripts/setup_venv.sh

demo:
	bash scripts/demo.sh

test:
	bash scripts/test.sh

lint: venv
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .
	.venv/bin/mypy -p rotto_dyn -p ballistic -p walking

bench: venv
	$(VENV_PY) bench/dynamics.py

urdf: venv
	.venv/bin/rotto urdf
