# Set-up on a fresh machine and the two README commands. A second run reuses .venv.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench assets grasps notebooks clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/drake-grasp demo

# The suite on both cores (pytest-xdist, a test file per worker so its module fixtures build once; 4.3-5.2 min
# of tests here against 7.7 in one process). `make test TEST_WORKERS=0` runs it in one process.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

grasps: $(STAMP)
	for spec in "wrench top" "wrench side" "screwdriver top" "sticker_book side" "cartoon_book side"; do \
	  for arm in right left; do $(BIN)/drake-grasp teach --object $${spec% *} --grasp $${spec#* } --arm $$arm --grasps models/grasps --out out/teach || exit 1; done; done

# Execute the notebooks in place, keeping their outputs (images made small) for readers who do not run them.
notebooks: $(STAMP)
	$(BIN)/python notebooks/execute.py

bench: $(STAMP)
	$(BIN)/drake-grasp bench

# Regenerate sdf/ (robots, objects, textures) from drake_grasp/assets.
assets: $(STAMP)
	$(BIN)/python -m drake_grasp.assets

clean:
	rm -rf out .pytest_cache
