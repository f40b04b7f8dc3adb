# flexbody — the README's commands.  `make demo` and `make test` set up first.
PY := .venv/bin/python
SCENE ?= scenes/cantilever_spinup.toml
OUT ?= out

.PHONY: setup demo test lint format clean

setup:
	bash scripts/setup.sh

# The default scene end to end: build the model, run both theories, plot under out/.
demo: setup
	.venv/bin/flexbody run $(SCENE) -o $(OUT)/cantilever_spinup

test: setup
	$(PY) -m pytest -q

lint: setup
	$(PY) -m ruff check . && $(PY) -m ruff format --check .

format: setup
	$(PY) -m ruff format . && $(PY) -m ruff check --fix .

clean:
	rm -rf $(OUT) .pytest_cache
