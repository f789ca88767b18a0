# The two commands of the quick start: `make demo` and `make test`. Each creates .venv on first use: `demo` with what
# the main job needs, `test` with the test tools as well.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo video reproduce test lint bench clean venv

# A .venv made by a Python older than 3.11 (or broken) is removed, with a message, and made again.
venv:
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "error: hexgait needs Python >= 3.11; $(PYTHON) is $$($(PYTHON) --version 2>&1). Run: make PYTHON=python3.11 ..." >&2; exit 2; }
	@if [ -d $(VENV) ] && ! $(BIN)/python -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then \
		echo "$(VENV) was made by an unsupported or missing Python; making it again with $$($(PYTHON) --version)"; \
		rm -rf $(VENV); \
	fi
	@[ -x $(BIN)/python ] || { echo "creating $(VENV) with $$($(PYTHON) --version)"; $(PYTHON) -m venv $(VENV); }

$(BIN)/.demo: pyproject.toml | venv
	@echo "installing hexgait and what the main job needs into $(VENV) (first run only, about a minute)"
	$(BIN)/python -m pip install --upgrade --progress-bar off pip
	$(BIN)/python -m pip install --progress-bar off -e .
	touch $@

$(BIN)/.test: pyproject.toml | venv
	@echo "installing hexgait with its test tools into $(VENV) (first run only, a few minutes)"
	$(BIN)/python -m pip install --upgrade --progress-bar off pip
	$(BIN)/python -m pip install --progress-bar off -e '.[dev]'
	touch $@ $(BIN)/.demo

# The main job: the paper's walk (wave gait, 10 mm/s, one 6 s cycle) in MuJoCo, its metrics, and its figures.
demo: venv $(BIN)/.demo
	mkdir -p $(OUT)
	$(BIN)/hexgait walk --plot $(OUT)/walk.png
	$(BIN)/hexgait gait --cycles 2 --plot $(OUT)/gait.png

# The same walk as a video (needs an off-screen GL: apt-get install libegl1 libgl1-mesa-dri).
video: venv $(BIN)/.demo
	mkdir -p $(OUT)
	$(BIN)/hexgait walk --video $(OUT)/walk.mp4

# The recorded numbers (tests/data/behaviour_recorded.json, docs/reproduction) are NumPy's AVX2 bits: its AVX-512
# loops round differently in the last bit (docs/studies.md, "Stale rows"), so the tests and the reproduction run on
# its AVX2 paths, on any CPU.
AVX2_PATHS = NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"

# The paper's four studies and REPORT.md against its claims (a few minutes on two cores; --quick: about one).
reproduce: venv $(BIN)/.demo
	$(AVX2_PATHS) $(BIN)/hexgait reproduce --out $(OUT)/reproduce

test: venv $(BIN)/.test
	$(AVX2_PATHS) $(BIN)/python -m pytest

lint: venv $(BIN)/.test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

bench: venv $(BIN)/.demo
	$(BIN)/python benchmarks/ik_throughput.py
	$(BIN)/python benchmarks/physics_step_cost.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .ruff_cache .hypothesis
