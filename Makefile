# Two commands do all set-up on a fresh machine: `make demo` and `make test`.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow bench lint clean baseline-mediapipe

$(BIN)/python:
	$(PY) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[dev]'
	touch $(STAMP)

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

clean:
	rm -rf $(VENV) $(MP_VENV) runs .pytest_cache
