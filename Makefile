# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow bench lint clean constraints baseline-mediapipe photoreal-env photoreal

$(BIN)/python:
	$(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# constraints.txt: the exact versions the project was tested with (the same libraries on a new machine)
$(STAMP): $(BIN)/python pyproject.toml constraints.txt
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# Refresh constraints.txt from the installed environment (after changing pyproject.toml).
constraints: $(STAMP)
	{ sed -n '1,3p' constraints.txt; $(BIN)/python -m pip freeze --exclude-editable | grep -v '^catpose'; } > constraints.txt.new
	mv constraints.txt.new constraints.txt

demo: $(STAMP)
	$(BIN)/catpose demo --out runs/demo

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 -m "not slow" tests

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m slow tests

bench: $(STAMP)
	scripts/run_benchmarks.sh runs/bench $(BENCH_ARGS)

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

# MediaPipe Objectron baseline: its own venv (mediapipe 0.10.21 pins numpy<2, protobuf<5) with the
# models from the npm package @mediapipe/objectron; needs npm. Then: catpose baseline mediapipe ...
MP_VENV := .venv-mediapipe
baseline-mediapipe:
	PY=$(PY) scripts/setup_mediapipe.sh $(MP_VENV)

# The photoreal check (docs/photoreal.md): Blender's bpy wheel in its own virtual environment
# (bpy 5.0.1 needs numpy < 2 and Python 3.11; catpose uses numpy 2).
BPY_VENV := .venv-bpy
BPY_VERSION := 5.0.1
PHOTOREAL_ARGS ?= --videos-per-category 4 --frames 8 --size 480,640 --samples 16

$(BPY_VENV)/.installed:
	$(PY) -m venv $(BPY_VENV) || python3 -m venv $(BPY_VENV)
	$(BPY_VENV)/bin/python -m pip install -q "bpy==$(BPY_VERSION)"
	$(BPY_VENV)/bin/python -c "import bpy; print('bpy', bpy.app.version_string)"
	touch $@

photoreal-env: $(BPY_VENV)/.installed

photoreal: $(STAMP) $(BPY_VENV)/.installed
	$(BIN)/catpose photoreal --out data/photoreal $(PHOTOREAL_ARGS) \
		--contact-sheet docs/images/photoreal_contact_sheet.png

clean:
	rm -rf $(VENV) $(MP_VENV) $(BPY_VENV) runs .pytest_cache
