"""The shape of the code: data flows one way, MuJoCo stays inside its fence, the registries are complete.

Layers, lowest first (a unit may import its own modules and any unit of a lower layer, never one of its own layer
or above):

 0. errors, fingerprint, mx106, budget — exceptions, the source hash, the servo's units, what a run may need
 1. description (and the package)    — the robot
 2. kinematics                       — frames, IK, FK
 3. gait, terrain, servos, urdf      — what the legs are told, the ground, the servo laws, the URDF export
 4. controllers                      — the controller seam
 5. settings, recording, run_statistics — a walk's settings; the time series every producer writes; its cost
 6. parameters                       — the parameter registry
 7. scenario                         — named parameters ↔ settings
 8. physics, hardware                — the two drivers of a controller: MuJoCo, the servo bus
 9. metrics                          — what a recording is judged by
10. walk                             — physics then metrics
11. plots, envs                      — figures; the Gymnasium environment (physics, controllers and metrics)
11.5 replay                          — a recording's video and figure again, without re-simulating
11.7 viewer                          — a recording (or a walk being simulated) in the browser
12. studies                          — sweeps, the store, the paper's studies, the report
13. cli                              — the command line, a thin shell
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hexgait

PACKAGE = Path(hexgait.__file__).parent
LAYERS = {
    "errors": 0,
    "fingerprint": 0,
    "mx106": 0,
    "budget": 0.5,  # uses errors
    "description": 1,
    "": 1.5,  # the package itself: its version and the description
    "kinematics": 2,
    "gait": 3,
    "terrain": 3,
    "servos": 3,
    "urdf": 3,
    "controllers": 4,
    "settings": 5,
    "recording": 5,
    "run_statistics": 5,
    "parameters": 6,
    "scenario": 7,
    "physics": 8,
    "hardware": 8,
    "metrics": 9,
    "walk": 10,
    "plots": 11,
    "envs": 11,
    "replay": 11.5,
    "compare": 11.6,
    "viewer": 11.7,
    "studies": 12,
    "cli": 13,
    "__main__": 14,
}
MUJOCO_FENCE = {"physics"}


def _modules() -> dict[str, Path]:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        name = ".".join(("hexgait", *(parts[:-1] if parts[-1] == "__init__" else parts)))
        modules[name] = path
    return modules


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports(path: Path) -> set[str]:
    """Every module an import statement in the file names, wherever the statement is (lazy imports count)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{alias.name}" for alias in node.names}
    return names


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}


def test_every_unit_has_a_layer():
    assert {_unit(m) for m in _modules()} <= set(LAYERS)


def test_no_import_goes_backward_or_sideways():
    bad = [
        f"{source} → {target}"
        for source, targets in _graph().items()
        for target in targets
        if _unit(target) != _unit(source) and LAYERS[_unit(target)] >= LAYERS[_unit(source)]
    ]
    assert not bad, "imports against the flow:\n" + "\n".join(sorted(bad))


def test_the_import_graph_has_no_cycle():
    graph = _graph()
    state: dict[str, int] = {}  # 1 on the current path, 2 done

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for target in sorted(graph[node]):
            if state.get(target) == 1:
                return [*path, node, target]
            if target not in state and (cycle := visit(target, [*path, node])):
                return cycle
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node, [])
            assert cycle is None, " → ".join(cycle)


def test_mujoco_is_imported_only_inside_its_fence():
    outside = [
        name
        for name, path in _modules().items()
        if _unit(name) not in MUJOCO_FENCE
        and any(m.split(".")[0] in ("mujoco", "mujoco_warp", "warp") for m in _imports(path))
    ]
    assert not outside


def test_the_hardware_the_scenario_and_the_kinematics_import_without_mujoco():
    code = "import sys, hexgait.hardware, hexgait.scenario, hexgait.kinematics; assert 'mujoco' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


@pytest.mark.parametrize(
    "module",
    [
        "hexgait.hardware.walker",
        "hexgait.hardware.emulator",
        "hexgait.metrics",
        "hexgait.recording",
        "hexgait.urdf",
        "hexgait.compare",  # a hardware log is compared without the physics
        "hexgait.cli",  # the command line loads the physics only for a command that needs it
    ],
)
def test_these_load_without_mujoco_too(module):
    code = f"import sys, {module}; assert 'mujoco' not in sys.modules"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_every_parameter_sets_a_field_that_exists():
    from hexgait.parameters import unknown_fields

    assert unknown_fields() == []


def test_the_parameter_table_in_the_docs_is_the_registry():
    from hexgait.parameters import markdown_table

    docs = (Path(__file__).parents[1] / "docs" / "parameters.md").read_text(encoding="utf-8")
    assert markdown_table() in docs, "docs/parameters.md is stale: regenerate it with python -m hexgait.parameters"


@given(
    st.fixed_dictionaries(
        {},
        optional={
            "gait": st.sampled_from(["wave", "tripod"]),
            "speed": st.floats(0.001, 0.03),
            "body_height": st.floats(0.05, 0.08),
            "duration": st.floats(0.5, 10.0).map(lambda s: round(s * 20) / 20),
            "timestep": st.sampled_from([0.0005, 0.001, 0.00125]),
            "terrain": st.sampled_from(["flat", "slope:12.5", "rough:0.02:7"]),
            "warmup_cycles": st.integers(0, 3),
        },
    )
)
@settings(max_examples=50, deadline=None)
def test_the_effective_parameters_of_a_walk_rebuild_its_settings(params):
    from hexgait.scenario import effective_parameters

    effective = effective_parameters(params)
    assert effective_parameters(effective) == effective
