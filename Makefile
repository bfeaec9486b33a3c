# Set-up on a fresh machine and the two README commands. A second run reuses .venv.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench assets clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/drake-grasp demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/drake-grasp bench

# Regenerate sdf/ (robots, objects, textures) from drake_grasp/assets.
assets: $(STAMP)
	$(BIN)/python -m drake_grasp.assets

clean:
	rm -rf out .pytest_cache
