# The two commands of the quick start: `make demo` and `make test`. Each creates .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo video reproduce test lint bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

# The main job: the paper's walk (wave gait, 10 mm/s, one 6 s cycle) in MuJoCo, its metrics, and its figures.
demo: $(BIN)/.installed
	$(BIN)/hexgait walk --plot $(OUT)/walk.png
	$(BIN)/hexgait gait --cycles 2 --plot $(OUT)/gait.png

# The same walk as a video (needs an off-screen GL: apt-get install libegl1 libgl1-mesa-dri).
video: $(BIN)/.installed
	$(BIN)/hexgait walk --video $(OUT)/walk.mp4

# The paper's four studies and REPORT.md against its claims (about two minutes on two cores; --quick: one).
reproduce: $(BIN)/.installed
	$(BIN)/hexgait reproduce --out $(OUT)/reproduce

test: $(BIN)/.installed
	$(BIN)/python -m pytest

lint: $(BIN)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

bench: $(BIN)/.installed
	$(BIN)/python benchmarks/ik_throughput.py
	$(BIN)/python benchmarks/physics_step_cost.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .hypothesis
