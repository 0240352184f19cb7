# The two commands of the README: `make demo` (set up, then run the default job) and `make test`.
.PHONY: setup demo test lint test-core bench freecad-install freecad-uninstall

setup:
	@bash scripts/setup.sh

demo: setup
	.venv/bin/coordasm demo

# Two processes (this machine has 2 cores); --dist loadfile keeps each file's tests, fixtures and FreeCAD
# sessions in one process.
test: setup
	.venv/bin/python -m pytest -q -n 2 --dist loadfile tests

# Style, dead code and the public API's types (config in pyproject.toml; tools pinned in requirements-dev.txt).
lint: setup
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .
	.venv/bin/vulture
	.venv/bin/mypy

bench: setup
	.venv/bin/python bench/bench_verify.py

# Link the checkout into FreeCAD's user Mod folder (the workbench then finds .venv/ by itself).
freecad-install: setup
	@bash scripts/freecad_install.sh

freecad-uninstall:
	@bash scripts/freecad_install.sh --uninstall
