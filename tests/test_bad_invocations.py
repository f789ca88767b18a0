"""A corpus of bad command-line invocations (issue "Not one traceback, no hang, no nonsense accepted").

Every case runs ``python -m hexgait ARGV`` as a real process, in its own empty folder (``tmp_path``, which is also
its working directory, so relative paths and default output files land there), after its setup wrote the files it
needs. A refused invocation must:

- exit with the status the rule demands: 2 for a user's mistake (1 only for a fault of the machine);
- print exactly one line on standard error, starting ``error:``, that contains every fragment of ``mentions`` (the
  bad value or the option it came from) and none of ``forbids`` (today's misleading wording), compared by words
  (``--duty-factor``, ``duty_factor`` and ``Duty factor`` all say "duty factor");
- print no ``Traceback``, on either stream;
- finish within its time limit, using less than :data:`MEMORY_LIMIT` with all its children: bad input is refused
  before any simulation;
- leave its folder exactly as it found it: no file created, changed or removed (a refused command does no work, and
  a store that is not ours is not touched).

A case of status 0 (a command that must work, e.g. without OSMesa) must exit 0 with no traceback and no ``error:``.
The tests after the table cover what does not fit it: a closed or full standard output, numbers that cannot be
right, outputs named without their extension, and a sweep whose main process is killed.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import json
import os
import re
import shlex
import signal
import sqlite3
import struct
import subprocess
import sys
import tempfile
import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from hexgait.description import default_robot_path

LIMIT = 60.0  # s: a refusal takes a few seconds of start-up, never a simulation
BEFORE_WORK = 12.0  # s: for a long walk (LONG) whose output path is bad: refused before it, not after it
RAY_LIMIT = 30.0  # s: "cannot reach the Ray cluster" within 30 s, not endless retries
MEMORY_LIMIT = 2 * 2**30  # bytes of resident memory, the process and its children together
FAST = "--servo mx106 --duration 0.5 --settle-time 0.2"  # a walk of a fraction of a second, when one runs at all
LONG = "--cycles 20"  # a walk of about 30 s: an output path checked only after it takes too long
NO_PORT = "--port /dev/hexgait-no-such-port"
ROOT = os.geteuid() == 0
ROOT_SKIP = "running as root: chmod does not stop root from writing"
OSMESA_SKIP = "OSMesa is installed here: the case needs a machine without it"
ROBOT_TEXT = default_robot_path().read_text(encoding="utf-8")

Setup = Callable[[Path], None]


# --- setups: each writes something into the case's folder ------------------------------------------------------


def text(name: str, content: str, encoding: str = "utf-8") -> Setup:
    return raw(name, content.encode(encoding))


def raw(name: str, data: bytes) -> Setup:
    def setup(folder: Path) -> None:
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)

    return setup


def directory(name: str, mode: int | None = None) -> Setup:
    def setup(folder: Path) -> None:
        (folder / name).mkdir(parents=True)
        if mode is not None:
            (folder / name).chmod(mode)

    return setup


def link(name: str, target: str) -> Setup:
    return lambda folder: (folder / name).symlink_to(target)


def robot(old: str, new: str, name: str = "bad.toml") -> Setup:
    """The shipped robot file with one line changed."""
    assert old in ROBOT_TEXT, f"the robot file has no {old!r} to replace"
    return text(name, ROBOT_TEXT.replace(old, new, 1))


def png(
    name: str, pixels: np.ndarray | None = None, truncate: int | None = None, size: tuple[int, int] | None = None
) -> Setup:
    """An 8-bit grayscale PNG of ``pixels`` (default a ramp over 4 m at the default grid spacing); ``truncate`` keeps
    only its first bytes; ``size`` (width, height) is written in its header instead of the real one."""
    if pixels is None:
        pixels = np.tile(np.linspace(0, 255, 81), (81, 1))
    rows, cols = pixels.shape
    width, height = size or (cols, rows)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    lines = b"".join(b"\x00" + bytes(row) for row in pixels.astype(np.uint8))
    data = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(lines))
        + chunk(b"IEND", b"")
    )
    return raw(name, data[:truncate])


def sqlite(name: str, *statements: str) -> Setup:
    def setup(folder: Path) -> None:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        with sqlite3.connect(folder / name) as db:
            for statement in statements:
                db.execute(statement)
        sqlite3.connect(folder / name).close()

    return setup


def results_store(name: str) -> Setup:
    """A valid, empty results store."""

    def setup(folder: Path) -> None:
        from hexgait.studies.store import ResultsStore

        ResultsStore(folder / name).close()

    return setup


def truncated_store(name: str) -> Setup:
    def setup(folder: Path) -> None:
        results_store(name)(folder)
        path = folder / name
        path.write_bytes(path.read_bytes()[:300])

    return setup


def chmod(name: str, mode: int) -> Setup:
    return lambda folder: (folder / name).chmod(mode)


FOREIGN_RESULTS = "CREATE TABLE results (id INTEGER PRIMARY KEY, patient TEXT, dose REAL)"
FOREIGN_ROW = "INSERT INTO results VALUES (1, 'someone else', 0.5)"
GRID = "[grid]\nbody_height = [0.05, 0.06]\n"
SMALL = np.full((3, 3), 128)


# --- the corpus ----------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One invocation: its arguments (split like a shell), what to write first, and what it must do."""

    id: str
    argv: str
    setup: tuple[Setup, ...] = ()
    mentions: tuple[str, ...] = ()
    forbids: tuple[str, ...] = ()
    status: int = 2
    limit: float = LIMIT
    env: tuple[tuple[str, str], ...] = ()
    clean: bool = True
    skip: str | None = None


def case(id: str, argv: str, *setup: Setup, **expected: object) -> pytest.param:
    """A corpus entry; ``mentions``, ``forbids``, ``status``, ``limit``, ``env``, ``clean`` and ``skip`` as in Case."""
    for key in ("mentions", "forbids"):
        if isinstance(expected.get(key), str):
            expected[key] = (expected[key],)
    entry = Case(id, argv, setup, **expected)  # type: ignore[arg-type]
    marks = [pytest.mark.skip(reason=entry.skip)] if entry.skip else []
    return pytest.param(entry, id=id, marks=marks)


def output_cases(
    prefix: str, command: str, option: str, suffix: str, *setup: Setup, limit: float = LIMIT
) -> list[pytest.param]:
    """An output path that cannot be written, six ways; refused before the work, so nothing is lost or left."""
    cases = [
        ("missing-dir", "nodir/out", (), "nodir", None),
        ("onto-dir", "taken", (directory(f"taken{suffix}"),), "taken", None),
        ("under-regular-file", "afile/out", (text("afile", "x"),), "afile", None),
        ("read-only-sysfs", "/sys/hexgait-out", (), "/sys", None if os.path.isdir("/sys") else "no /sys here"),
        ("read-only-chmod", "locked/out", (directory("locked", 0o555),), "locked", ROOT_SKIP if ROOT else None),
        ("full-disk", "full", (link(f"full{suffix}", "/dev/full"),), "full", None),
    ]
    return [
        case(
            f"{prefix}-{kind}",
            f"{command} {option} {path}{suffix}",
            *setup,
            *more,
            mentions=mention,
            limit=limit,
            skip=skip,
        )
        for kind, path, more, mention, skip in cases
    ]


def store_cases(prefix: str, run: str, reads: bool = False) -> list[pytest.param]:
    """A results store that is not ours to write: not SQLite, truncated, someone else's table, read-only (which a
    command that only ``reads`` the store reads)."""
    return [
        case(
            f"{prefix}-not-sqlite",
            f"{run} store.sqlite",
            text("store.sqlite", "these are my notes\n"),
            mentions="store.sqlite",
        ),
        case(f"{prefix}-png-as-store", f"{run} store.sqlite", png("store.sqlite"), mentions="store.sqlite"),
        case(
            f"{prefix}-truncated-sqlite",
            f"{run} store.sqlite",
            truncated_store("store.sqlite"),
            mentions="store.sqlite",
        ),
        case(
            f"{prefix}-someone-elses-results-table",
            f"{run} store.sqlite",
            sqlite("store.sqlite", FOREIGN_RESULTS, FOREIGN_ROW),
            mentions=("store.sqlite", "results"),
        ),
        case(
            f"{prefix}-read-only-file",
            f"{run} store.sqlite",
            results_store("store.sqlite"),
            chmod("store.sqlite", 0o444),
            mentions=() if reads else "store.sqlite",
            status=0 if reads else 2,
            clean=not reads,
            skip=ROOT_SKIP if ROOT else None,
        ),
        case(
            f"{prefix}-is-a-directory",
            f"{run} store.sqlite",
            directory("store.sqlite"),
            mentions=("store.sqlite", "directory"),
        ),
    ]


def study_file(id: str, setup: Setup, mentions: str | tuple[str, ...]) -> pytest.param:
    """`sweep --study s.toml` with a study file that cannot be used."""
    return case(f"study-file-{id}", "sweep --study s.toml", setup, mentions=mentions)


def toml(content: str) -> Setup:
    return text("s.toml", content)


def heightmap(id: str, spec: str, *setup: Setup, command: str = "", **expected: object) -> pytest.param:
    """A heightmap terrain that cannot be used; by default in `hexgait model`, where nothing is simulated."""
    expected.setdefault("mentions", spec.split(":")[0])  # the file's name
    return case(f"heightmap-{id}", f"{command or MODEL} --terrain heightmap:{spec}", *setup, **expected)


def bad_robot(id: str, old: str, new: str, command: str = "robot", **expected: object) -> pytest.param:
    """The shipped robot file with one number made non-finite, absurd or of the wrong type; the message names the
    key."""
    expected.setdefault("mentions", new.split("=")[0].strip())
    return case(f"robot-{id}", f"{command} --robot bad.toml", robot(old, new), **expected)


SWEEP = f"sweep --param body_height=0.05,0.06 {FAST}"
OPTIMIZE = "optimize --trials 2 --servo mx106"
HW_WALK = f"hw walk {NO_PORT}"
HW_SCAN = f"hw scan {NO_PORT}"
STUDY = "study slope --quick --out o"
REPRODUCE = "reproduce --quick --out o"
MODEL = "model --export s.xml"
ROBOT = "robot --robot bad.toml"
EMULATE_LIMIT = 20.0  # s: an emulator that starts runs until it is stopped

CASES = [
    # --- output paths: checked before the work starts ---------------------------------------------------------------
    *output_cases("gait-plot", "gait", "--plot", ".png"),
    *output_cases("walk-plot", f"walk {LONG}", "--plot", ".png", limit=BEFORE_WORK),
    *output_cases("walk-record", f"walk {LONG}", "--record", ".npz", limit=BEFORE_WORK),
    *output_cases("walk-video", f"walk {LONG}", "--video", ".mp4", limit=BEFORE_WORK),
    *output_cases("model-export", "model", "--export", ".xml"),
    case("export-urdf-missing-dir", "model --export nodir/robot.urdf", mentions="nodir"),
    case("export-urdf-under-regular-file", "model --export afile/robot.urdf", text("afile", "x"), mentions="afile"),
    *output_cases("export-output", "results export --db r.sqlite", "--output", ".csv", results_store("r.sqlite")),
    *output_cases("sweep-db", SWEEP, "--db", ".sqlite"),
    *output_cases("optimize-db", OPTIMIZE, "--db", ".sqlite"),
    *output_cases("hw-walk-record", HW_WALK, "--record", ".npz"),
    case("study-out-is-a-file", "study slope --quick --out afile", text("afile", "x"), mentions="afile"),
    case("study-out-under-regular-file", "study slope --quick --out afile/o", text("afile", "x"), mentions="afile"),
    case("study-out-read-only-sysfs", "study slope --quick --out /sys/hexgait-study", mentions="/sys"),
    case("reproduce-out-is-a-file", "reproduce --quick --out afile", text("afile", "x"), mentions="afile"),
    case("reproduce-out-under-regular-file", "reproduce --quick --out afile/o", text("afile", "x"), mentions="afile"),
    case("reproduce-out-read-only-sysfs", "reproduce --quick --out /sys/hexgait-reproduce", mentions="/sys"),
    # --- stores that are not ours to write ------------------------------------------------------------------------
    *store_cases("sweep-db", f"{SWEEP} --db"),
    *store_cases("optimize-db", f"{OPTIMIZE} --db"),
    *store_cases("export-db", "results export --output o.csv --db", reads=True),
    case(
        "export-db-empty-file",
        "results export --db empty.sqlite --output o.csv",
        raw("empty.sqlite", b""),
        mentions="empty.sqlite",
    ),
    case(
        "export-db-sqlite-without-results",
        "results export --db other.sqlite --output o.csv",
        sqlite("other.sqlite", "CREATE TABLE notes (body TEXT)"),
        mentions="other.sqlite",
    ),
    case(
        "optimize-db-foreign-optuna-tables",
        f"{OPTIMIZE} --db store.sqlite",
        sqlite("store.sqlite", "CREATE TABLE studies (name TEXT, owner TEXT)"),
        mentions="store.sqlite",
    ),
    case("study-store-not-sqlite", STUDY, text("o/results.sqlite", "notes\n"), mentions="results.sqlite"),
    case(
        "reproduce-store-someone-elses",
        REPRODUCE,
        sqlite("o/results.sqlite", FOREIGN_RESULTS, FOREIGN_ROW),
        mentions="results.sqlite",
    ),
    # --- study files -----------------------------------------------------------------------------------------------
    study_file("binary", raw("s.toml", bytes(range(256)) * 4), "s.toml"),
    study_file("utf16", text("s.toml", GRID, "utf-16"), "s.toml"),
    study_file("latin1", text("s.toml", "# étude\n" + GRID, "latin-1"), "s.toml"),
    study_file("is-a-directory", directory("s.toml"), ("s.toml", "directory")),
    study_file("grid-is-a-number", toml("grid = 5\n"), "grid"),
    study_file("fixed-is-a-string", toml('fixed = "x"\n' + GRID), "fixed"),
    study_file("grid-is-array-of-tables", toml("[[grid]]\nbody_height = 0.05\n"), "grid"),
    study_file("grid-value-is-a-number", toml("[grid]\nbody_height = 5\n"), "body_height"),
    study_file("grid-value-is-a-table", toml("[grid.body_height]\nlow = 0.05\n"), "body_height"),
    study_file("fixed-bool-as-count", toml("[fixed]\ncycles = true\n" + GRID), "cycles"),
    study_file("fixed-timestep-zero", toml("[fixed]\ntimestep = 0.0\nservo = 'mx106'\n" + GRID), "timestep"),
    study_file("unknown-parameter", toml("[grid]\nbody_hieght = [0.05]\n"), "body_hieght"),
    # --- heightmaps ------------------------------------------------------------------------------------------------
    heightmap("corrupt-png", "hm.png:0.1", raw("hm.png", b"\x89PNG\r\n\x1a\n" + b"not an image" * 8)),
    heightmap("truncated-png", "hm.png:0.1", png("hm.png", truncate=60)),
    heightmap("empty-png", "hm.png:0.1", raw("hm.png", b"")),
    heightmap("text-named-png", "hm.png:0.1", text("hm.png", "0,0\n0,0\n")),
    heightmap("png-is-a-directory", "hm.png:0.1", directory("hm.png"), mentions=("hm.png", "directory")),
    heightmap("png-header-claims-huge-size", "hm.png:0.1", png("hm.png", size=(200000, 200000))),
    heightmap("walk-truncated-png", "hm.png:0.1", png("hm.png", truncate=100), command=f"walk {FAST}"),
    heightmap("scale-zero", "hm.png:0", png("hm.png")),
    heightmap("scale-negative", "hm.png:-0.1", png("hm.png"), mentions="-0.1"),
    heightmap("scale-above-1m", "hm.png:2", png("hm.png")),
    heightmap("walk-scale-1e6", "hm.png:1e6", png("hm.png"), command=f"walk {FAST}", mentions="1e6"),
    heightmap("scale-nan", "hm.png:nan", png("hm.png")),
    heightmap("scale-empty", "hm.png:", png("hm.png")),
    heightmap("png-smaller-than-robot", "hm.png:0.1", png("hm.png", SMALL)),
    heightmap("walk-png-smaller-than-robot", "hm.png:0.05", png("hm.png", SMALL), command=f"walk {FAST}"),
    heightmap("csv-smaller-than-robot", "hm.csv", text("hm.csv", "0,0.01\n0.01,0\n")),
    heightmap("csv-empty", "hm.csv", text("hm.csv", "")),
    heightmap("csv-ragged", "hm.csv", text("hm.csv", "0,0,0\n0,0\n0,0,0\n")),
    heightmap("csv-nan", "hm.csv", text("hm.csv", "\n".join(["0," * 80 + "nan"] * 81))),
    heightmap("csv-binary", "hm.csv", raw("hm.csv", bytes(range(256)))),
    heightmap("csv-altitudes-1e9-m", "hm.csv", text("hm.csv", "\n".join([",".join(["1e9"] * 81)] * 81))),
    heightmap("missing-file", "nothere.png:0.1", mentions="nothere.png"),
    case("terrain-empty-string", f"walk {FAST} --terrain ''", mentions="terrain"),
    case("model-terrain-empty-string", f"{MODEL} --terrain ''", mentions="terrain"),
    case("terrain-unknown", f"{MODEL} --terrain lava", mentions="lava"),
    case("terrain-slope-90", f"{MODEL} --terrain slope:90", mentions="90"),
    case("terrain-slope-nan", f"{MODEL} --terrain slope:nan", mentions="slope"),
    case("terrain-rough-zero", f"{MODEL} --terrain rough:0", mentions="rough"),
    case("terrain-rough-bad-seed", f"{MODEL} --terrain rough:0.05:x", mentions="x"),
    case("terrain-flat-with-argument", f"{MODEL} --terrain flat:1", mentions="flat:1"),
    case("grid-spacing-zero", f"{MODEL} --terrain rough:0.05 --grid-spacing 0", mentions="grid spacing"),
    # --- timesteps -------------------------------------------------------------------------------------------------
    case("walk-timestep-zero", "walk --timestep 0", mentions="timestep"),
    case(
        "walk-timestep-negative",
        "walk --timestep -0.001",
        mentions=("timestep", "-0.001"),
        forbids="whole number of steps",
    ),
    case(
        "walk-timestep-minus-50", "walk --timestep -50", mentions=("timestep", "-50"), forbids="whole number of steps"
    ),
    case("walk-timestep-nan", "walk --timestep nan", mentions="timestep"),
    case("walk-timestep-1e-9-absurd", "walk --timestep 1e-9", mentions="timestep"),
    case("walk-timestep-empty", "walk --timestep ''", mentions="timestep"),
    case("model-timestep-zero", "model --export s.xml --timestep 0", mentions="timestep"),
    case("model-timestep-negative", "model --export s.xml --timestep -0.001", mentions="timestep"),
    case("sweep-timestep-zero", "sweep --param body_height=0.05,0.06 --timestep 0", mentions="timestep"),
    case("sweep-param-timestep-zero", f"sweep --param timestep=0,0.002 {FAST}", mentions="timestep"),
    case("optimize-timestep-zero", f"{OPTIMIZE} --timestep 0", mentions="timestep"),
    # --- huge counts: refused up front with an estimate ------------------------------------------------------------
    case("walk-cycles-1e9", "walk --cycles 1e9", mentions="cycles"),
    case("walk-duration-1e9", "walk --duration 1e9", mentions="duration"),
    case("walk-settle-time-1e9", "walk --settle-time 1e9", mentions="settle"),
    case("walk-warmup-cycles-1e9", "walk --warmup-cycles 1e9", mentions="warm"),
    case("gait-cycles-1e9", "gait --cycles 1e9", mentions="cycles"),
    case("gait-cycle-time-1e9", "gait --cycle-time 1e9 --speed 0", mentions="cycle time"),
    case("gait-rate-1e9", "gait --rate 1e9", mentions="rate"),
    case("sweep-range-of-1e9-points", "sweep --param body_height=0.05:0.1:1000000000", mentions="body_height"),
    case(
        "sweep-grid-of-1e9-points",
        "sweep --param body_height=0.05:0.1:1000 --param step_height=0.01:0.05:1000 --param foot_radius=0.3:0.35:1000",
        mentions="points",
    ),
    case(
        "sweep-study-file-1e9-points",
        "sweep --study s.toml",
        text("s.toml", '[grid]\nbody_height = "0.05:0.1:1e9"\n'),
        mentions="body_height",
    ),
    case("sweep-cycles-1e9", "sweep --param body_height=0.05,0.06 --cycles 1e9", mentions="cycles"),
    case("sweep-param-cycles-1e9", "sweep --param cycles=1,1e9", mentions="cycles"),
    case("optimize-trials-1e12", "optimize --trials 1e12", mentions="trials"),
    case("study-warmup-cycles-1e9", "study body-height --quick --out o --warmup-cycles 1e9", mentions="warm"),
    case("study-rate-zero", "study slope --quick --out o --rate 0", mentions="rate"),
    case("sweep-reactive-rate-250", f"sweep --param controller=reactive --param rate=250 {FAST}", mentions="250"),
    case("study-reactive-rate-250", "study slope --quick --out o --controller reactive --rate 250", mentions="250"),
    case("study-controller-unknown", "study rough --quick --out o --controller fixed,bogus", mentions="bogus"),
    case("study-controller-empty", "study rough --quick --out o --controller ''", mentions="controller"),
    case("study-slope-two-controllers", "study slope --quick --out o --controller fixed,reactive", mentions="slope"),
    case(
        "reproduce-controller-repeated", "reproduce --quick --out o --controller reactive,reactive", mentions="repeat"
    ),
    case("hw-walk-cycles-1e9", f"{HW_WALK} --cycles 1e9", mentions="cycles"),
    # --- robot files: every number finite and physical -------------------------------------------------------------
    bad_robot("torque-limit-inf", "torque_limit = 5.0", "torque_limit = inf"),
    bad_robot("walk-torque-limit-inf", "torque_limit = 5.0", "torque_limit = inf", command=f"walk {FAST}"),
    bad_robot("kp-inf", "kp = 0.2", "kp = inf"),
    bad_robot("walk-kp-inf", "kp = 0.2", "kp = inf", command="walk"),
    bad_robot("gait-ki-inf", "ki = 0.05", "ki = inf", command="gait"),
    bad_robot("model-kd-inf", "kd = 0.0", "kd = inf", command=MODEL),
    bad_robot("gear-ratio-1e300", "gear_ratio = 225.0", "gear_ratio = 1e300"),
    bad_robot("model-gear-ratio-1e300", "gear_ratio = 225.0", "gear_ratio = 1e300", command=MODEL),
    bad_robot("stall-current-1e-300", "stall_current = 5.2", "stall_current = 1e-300"),
    bad_robot("sweep-stall-current-1e-300", "stall_current = 5.2", "stall_current = 1e-300", command=SWEEP),
    bad_robot("stall-torque-1e300", "stall_torque = 8.4", "stall_torque = 1e300"),
    bad_robot("voltage-inf", "voltage = 12.0", "voltage = inf"),
    bad_robot("speed-limit-inf", "speed_limit_rpm = 45.0", "speed_limit_rpm = inf"),
    bad_robot("no-load-speed-1e300", "no_load_speed_rpm = 45.0", "no_load_speed_rpm = 1e300"),
    bad_robot("rotor-inertia-1e300", "rotor_inertia = 1.0e-7", "rotor_inertia = 1e300"),
    bad_robot("servo-friction-inf", "friction = 0.05", "friction = inf"),
    bad_robot("firmware-p-gain-inf", "p_gain = 32", "p_gain = inf"),
    bad_robot("body-mass-true", "mass = 1.5", "mass = true"),
    bad_robot("gait-body-mass-true", "mass = 1.5", "mass = true", command="gait"),
    bad_robot("body-mass-string", "mass = 1.5", 'mass = "1.5"'),
    bad_robot("body-mass-1e-300", "mass = 1.5", "mass = 1e-300"),
    bad_robot("torque-limit-string", "torque_limit = 5.0", 'torque_limit = "5"'),
    bad_robot("servo-size-nan-first", "size = [0.0402,", "size = [nan,"),
    bad_robot("servo-size-nan-middle", "size = [0.0402, 0.0651,", "size = [0.0402, nan,"),
    bad_robot("servo-size-1e300", "size = [0.0402,", "size = [1e300,"),
    bad_robot("body-length-nan", "length = 0.18", "length = nan"),
    bad_robot("femur-nan", "femur = 0.12 ", "femur = nan "),
    bad_robot("femur-1e-300", "femur = 0.12 ", "femur = 1e-300 "),
    bad_robot("link-mass-1e-300", "coxa = 0.04", "coxa = 1e-300"),
    bad_robot("mount-x-nan", "x = 0.0884, y = 0.0884", "x = nan, y = 0.0884"),
    bad_robot("joint-limit-nan", "coxa = [-70.0, 70.0]", "coxa = [nan, 70.0]"),
    bad_robot("hw-emulate-kp-inf", "kp = 0.2", "kp = inf", command="hw emulate", limit=EMULATE_LIMIT),
    case("robot-file-binary", ROBOT, raw("bad.toml", bytes(range(256))), mentions="bad.toml"),
    case("robot-file-utf16", ROBOT, text("bad.toml", ROBOT_TEXT, "utf-16"), mentions="bad.toml"),
    case("robot-file-empty", ROBOT, text("bad.toml", ""), mentions="bad.toml"),
    case("robot-file-not-toml", ROBOT, text("bad.toml", "name = [\n"), mentions="bad.toml"),
    case("robot-is-a-directory", "robot --robot rdir", directory("rdir"), mentions=("rdir", "robot.toml")),
    case("sweep-robot-is-a-directory", f"{SWEEP} --robot rdir", directory("rdir"), mentions=("rdir", "robot.toml")),
    case("walk-robot-is-a-directory", "walk --robot rdir", directory("rdir"), mentions=("rdir", "robot.toml")),
    case(
        "optimize-robot-is-a-directory", f"{OPTIMIZE} --robot rdir", directory("rdir"), mentions=("rdir", "robot.toml")
    ),
    case("fk-robot-missing", "fk 0,0,0,0 --robot missing.toml", mentions="missing.toml"),
    # --- refused study and reproduce leave nothing behind ----------------------------------------------------------
    case("study-workers-zero", f"{STUDY} --workers 0", mentions="workers"),
    case("study-robot-missing", f"{STUDY} --robot missing.toml", mentions="missing.toml"),
    case("study-robot-bad-number", f"{STUDY} --robot bad.toml", robot("kp = 0.2", "kp = -1"), mentions="kp"),
    case("study-robot-is-a-directory", f"{STUDY} --robot rdir", directory("rdir"), mentions=("rdir", "robot.toml")),
    case("study-warmup-negative", f"{STUDY} --warmup-cycles -1", mentions="warm"),
    case("study-unknown", "study gallop --out o", mentions="gallop"),
    case(
        "study-backend-ray-unreachable",
        f"{STUDY} --backend ray --address 127.0.0.1:1",
        mentions="127.0.0.1:1",
        limit=RAY_LIMIT,
    ),
    case("reproduce-workers-zero", f"{REPRODUCE} --workers 0", mentions="workers"),
    case("reproduce-workers-fraction", f"{REPRODUCE} --workers 1.5", mentions="workers"),
    case("reproduce-robot-missing", f"{REPRODUCE} --robot missing.toml", mentions="missing.toml"),
    case(
        "reproduce-robot-bad-number",
        f"{REPRODUCE} --robot bad.toml",
        robot("torque_limit = 5.0", "torque_limit = 0"),
        mentions="torque_limit",
    ),
    case("reproduce-address-without-ray", f"{REPRODUCE} --address 127.0.0.1:1", mentions="address"),
    # --- optimize --------------------------------------------------------------------------------------------------
    case("optimize-seed-negative", f"{OPTIMIZE} --seed -1", mentions="seed"),
    case("optimize-seed-fraction", f"{OPTIMIZE} --seed 1.5", mentions="seed"),
    case("optimize-seed-too-large", f"{OPTIMIZE} --seed 1e10", mentions="seed"),
    case("optimize-trials-zero", "optimize --trials 0", mentions="trials"),
    case("optimize-trials-negative", "optimize --trials -3", mentions="trials"),
    case("optimize-trials-fraction", "optimize --trials 2.5", mentions="trials"),
    case("optimize-speed-nan", f"{OPTIMIZE} --speed nan", mentions="speed"),
    case("optimize-warmup-negative", f"{OPTIMIZE} --warmup-cycles -1", mentions="warm"),
    case("optimize-no-trial-can-walk-steep-slope", f"{OPTIMIZE} --terrain slope:80", mentions="slope", clean=False),
    case(
        "optimize-no-trial-can-walk-slippery-slope",
        f"{OPTIMIZE} --terrain slope:40 --friction 0.1",
        mentions="friction",
        clean=False,
    ),
    case("optimize-no-trial-can-walk-speed-zero", f"{OPTIMIZE} --speed 0", mentions="speed", clean=False),
    case("optimize-no-trial-can-walk-speed-10", f"{OPTIMIZE} --speed 10", mentions="speed", clean=False),
    # --- hardware --------------------------------------------------------------------------------------------------
    case("hw-scan-ids-reversed", f"{HW_SCAN} --ids 5:1", mentions="5:1"),
    case("hw-scan-ids-not-numbers", f"{HW_SCAN} --ids a:b", mentions="'a"),
    case("hw-scan-ids-above-252", f"{HW_SCAN} --ids 0:300", mentions="300"),
    case("hw-scan-ids-negative", f"{HW_SCAN} --ids -1:5", mentions="-1"),
    case("hw-scan-ids-one-number", f"{HW_SCAN} --ids 7", mentions="7"),
    case("hw-scan-ids-three-parts", f"{HW_SCAN} --ids 0:5:1", mentions="0:5:1"),
    case("hw-scan-baud-zero", f"{HW_SCAN} --baud 0", mentions="baud"),
    case("hw-scan-baud-absurd", f"{HW_SCAN} --baud 1e12", mentions="baud"),
    case("hw-scan-retries-zero", f"{HW_SCAN} --retries 0", mentions="retries"),
    case("hw-scan-protocol-3", f"{HW_SCAN} --protocol 3", mentions="3"),
    case("hw-scan-port-missing", HW_SCAN, mentions="hexgait-no-such-port"),
    case("hw-scan-port-dev-null", "hw scan --port /dev/null", mentions="/dev/null"),
    case("hw-scan-port-regular-file", "hw scan --port afile", text("afile", "x"), mentions="afile"),
    case("hw-walk-read-every-zero", f"{HW_WALK} --read-every 0", mentions="read every"),
    case("hw-walk-homing-speed-zero", f"{HW_WALK} --homing-speed 0", mentions="homing speed"),
    case("hw-walk-homing-speed-negative", f"{HW_WALK} --homing-speed -1", mentions="homing speed"),
    case("hw-walk-late-budget-zero", f"{HW_WALK} --late-budget 0", mentions="late budget"),
    case("hw-walk-late-budget-a-minute", f"{HW_WALK} --late-budget 60000", mentions="60000 ms"),
    case("hw-walk-on-exit-unknown", f"{HW_WALK} --on-exit explode", mentions="explode"),
    case("hw-walk-cycles-zero", f"{HW_WALK} --cycles 0", mentions="cycles"),
    case("hw-walk-body-height-out-of-reach", f"{HW_WALK} --body-height 0.5", mentions="reach"),
    case("hw-walk-controller-unknown", f"{HW_WALK} --controller psychic", mentions="psychic"),
    case("hw-walk-sensing-ideal", f"{HW_WALK} --controller reactive --sensing ideal", mentions="--sensing"),
    case("hw-walk-sensor-delay", f"{HW_WALK} --controller reactive --sensor-delay 0.02", mentions="--sensor-delay"),
    case("hw-walk-sensor-noise", f"{HW_WALK} --sensor-noise 1", mentions="--sensor-noise"),
    case("hw-walk-reactive-disable-fixed", f"{HW_WALK} --reactive-disable posture", mentions="--reactive-disable"),
    case(
        "hw-walk-reactive-disable-unknown",
        f"{HW_WALK} --controller reactive --reactive-disable wings",
        mentions="wings",
    ),
    case("hw-walk-reactive-read-every-2", f"{HW_WALK} --controller reactive --read-every 2", mentions="read every"),
    case("hw-walk-reactive-rate-too-high", f"{HW_WALK} --controller reactive --rate 200", mentions="200"),
    case(
        "hw-walk-robot-bad",
        f"{HW_WALK} --robot bad.toml",
        robot("torque_limit = 5.0", "torque_limit = inf"),
        mentions="torque_limit",
    ),
    case("hw-emulate-missing-unknown-id", "hw emulate --missing 99", mentions="99", limit=EMULATE_LIMIT),
    case("hw-emulate-missing-not-a-number", "hw emulate --missing x", mentions="x", limit=EMULATE_LIMIT),
    case("hw-emulate-missing-negative", "hw emulate --missing -1", mentions="-1", limit=EMULATE_LIMIT),
    case("hw-emulate-corrupt-every-negative", "hw emulate --corrupt-every -1", mentions="corrupt", limit=EMULATE_LIMIT),
    case(
        "hw-emulate-corrupt-every-fraction", "hw emulate --corrupt-every 1.5", mentions="corrupt", limit=EMULATE_LIMIT
    ),
    case("hw-emulate-corrupt-after-nan", "hw emulate --corrupt-after nan", mentions="corrupt", limit=EMULATE_LIMIT),
    case("hw-emulate-delay-negative", "hw emulate --delay-ms -5", mentions="delay", limit=EMULATE_LIMIT),
    case("hw-emulate-silent-after-negative", "hw emulate --silent-after -1", mentions="silent", limit=EMULATE_LIMIT),
    case("hw-emulate-overload-no-time", "hw emulate --overload 7", mentions="7", limit=EMULATE_LIMIT),
    case("hw-emulate-overload-unknown-id", "hw emulate --overload 99@1", mentions="99", limit=EMULATE_LIMIT),
    case("hw-emulate-overload-negative-time", "hw emulate --overload 7@-1", mentions="overload", limit=EMULATE_LIMIT),
    case("hw-emulate-protocol-3", "hw emulate --protocol 3", mentions="3", limit=EMULATE_LIMIT),
    case("hw-emulate-baud-negative", "hw emulate --baud -5", mentions="-5", limit=EMULATE_LIMIT),
    case("hw-emulate-baud-zero", "hw emulate --physics --baud 0", mentions="baud", limit=EMULATE_LIMIT),
    case("hw-emulate-terrain-unknown", "hw emulate --physics --terrain moon", mentions="moon", limit=EMULATE_LIMIT),
    case("hw-emulate-servo-unknown", "hw emulate --physics --servo dc", mentions="dc", limit=EMULATE_LIMIT),
    case(
        "hw-emulate-timestep-too-coarse",
        "hw emulate --physics --timestep 0.01",
        mentions="timestep",
        limit=EMULATE_LIMIT,
    ),
    case("hw-emulate-max-lag-zero", "hw emulate --physics --max-lag 0", mentions="max lag", limit=EMULATE_LIMIT),
    case("hw-emulate-max-lag-nan", "hw emulate --physics --max-lag nan", mentions="max lag", limit=EMULATE_LIMIT),
    case("hw-emulate-record-not-npz", "hw emulate --physics --record run.txt", mentions=".npz", limit=EMULATE_LIMIT),
    case(
        "hw-emulate-terrain-without-physics",
        "hw emulate --terrain slope:10",
        mentions=("--terrain", "--physics"),
        limit=EMULATE_LIMIT,
    ),
    case(
        "hw-emulate-record-without-physics",
        "hw emulate --record run.npz",
        mentions=("--record", "--physics"),
        limit=EMULATE_LIMIT,
    ),
    # --- ray -------------------------------------------------------------------------------------------------------
    case(
        "sweep-ray-unreachable", f"{SWEEP} --backend ray --address 127.0.0.1:1", mentions="127.0.0.1:1", limit=RAY_LIMIT
    ),
    case(
        "sweep-ray-address-not-an-address",
        f"{SWEEP} --backend ray --address not-an-address",
        mentions="not-an-address",
        limit=RAY_LIMIT,
    ),
    case("sweep-address-without-ray", f"{SWEEP} --address 127.0.0.1:1", mentions="address"),
    case("sweep-backend-unknown", f"{SWEEP} --backend dask", mentions="dask"),
    # --- OSMesa missing: what renders nothing works, --video says what to install ----------------------------------
    *[
        case(
            f"osmesa-missing-{name}-works",
            argv,
            status=0,
            env=(("MUJOCO_GL", "osmesa"),),
            skip=OSMESA_SKIP if ctypes.util.find_library("OSMesa") else None,
        )
        for name, argv in (
            ("robot", "robot"),
            ("ik", "ik 0.22,-0.03,-0.1 --leg RM"),
            ("fk", "fk 0,-1.1,2.0,0.67"),
            ("gait-json", "gait --json"),
            ("walk-json", f"walk {FAST} --json"),
        )
    ],
    case(
        "osmesa-missing-video-says-what-to-install",
        f"walk {FAST} --video v.mp4",
        mentions=("osmesa", "install"),
        env=(("MUJOCO_GL", "osmesa"),),
        skip=OSMESA_SKIP if ctypes.util.find_library("OSMesa") else None,
    ),
    # --- kinematics ------------------------------------------------------------------------------------------------
    case("ik-minus-inf", "ik -inf,0,0", mentions="-inf"),
    case("ik-nan", "ik nan,0,0", mentions="nan"),
    case("ik-overflow-to-inf", "ik 1e400,0,0", mentions="1e400"),
    case("ik-empty-coordinate", "ik 0.2,,0", mentions="0.2,,0"),
    case("ik-semicolons", "ik '0.2;0;0'", mentions="0.2;0;0"),
    case("ik-second-point-short", "ik 0.22,-0.03,-0.1 0.2,0", mentions="0.2,0"),
    case("ik-no-point", "ik --leg LF", mentions="X,Y,Z"),
    case("ik-frame-unknown", "ik 0.2,0,-0.1 --frame world", mentions="world"),
    case("ik-solution-3", "ik 0.2,0,-0.1 --solution 3", mentions="3"),
    case("ik-leg-lowercase", "ik 0.2,0,-0.1 --leg lf", mentions="lf"),
    case("fk-minus-inf", "fk -inf,0,0,0", mentions="-inf"),
    case("fk-nan", "fk nan,0,0,0", mentions="nan"),
    case("fk-three-angles", "fk 0,0,0", mentions="0,0,0"),
    case("fk-leg-unknown", "fk 0,0,0,0 --leg XX", mentions="XX"),
    # --- gait options ----------------------------------------------------------------------------------------------
    case("gait-unknown", "gait --gait gallop", mentions="gallop"),
    case("gait-duty-factor-zero", "gait --duty-factor 0", mentions="duty factor"),
    case("gait-duty-factor-one", "gait --duty-factor 1", mentions="duty factor"),
    case("gait-duty-factor-above-one", "gait --duty-factor 1.5", mentions="duty factor"),
    case("gait-duty-factor-nan", "gait --duty-factor nan", mentions="duty factor"),
    case("gait-liftoff-phase-without-value", "gait --duty-factor 0.5 --liftoff-phase LF=0,LM", mentions="LM"),
    case("gait-liftoff-phase-not-a-number", "gait --duty-factor 0.5 --liftoff-phase LF=x", mentions="x"),
    case("gait-liftoff-phase-unknown-leg", "gait --duty-factor 0.5 --liftoff-phase XX=0.5", mentions="XX"),
    case("gait-liftoff-phase-missing-legs", "gait --duty-factor 0.5 --liftoff-phase LF=0", mentions="missing"),
    case("gait-liftoff-phase-without-duty-factor", "gait --liftoff-phase LF=0", mentions="duty factor"),
    case("gait-phase-offsets-renamed", "gait --duty-factor 0.5 --phase-offsets LF=0", mentions="--liftoff-phase"),
    case(
        "gait-liftoff-phase-out-of-range",
        "gait --duty-factor 0.5 --liftoff-phase LF=1.5,LM=0,LR=0.5,RF=0,RM=0.5,RR=0",
        mentions="1.5",
    ),
    case(
        "gait-liftoff-phase-repeated-leg",
        "gait --duty-factor 0.5 --liftoff-phase LF=0,LF=0.5,LM=0,LR=0.5,RF=0,RM=0.5,RR=0",
        mentions="LF",
    ),
    case("gait-cycle-time-zero", "gait --cycle-time 0", mentions="cycle time"),
    case("gait-cycle-time-negative", "gait --cycle-time -6", mentions="cycle time"),
    case("gait-speed-minus-inf", "gait --speed -inf", mentions="inf"),
    case("gait-speed-three-numbers", "gait --speed 0.01,0.02,0.03", mentions="speed"),
    case("gait-speed-empty-list", "gait --speed ,", mentions="speed"),
    case("gait-speed-absurd", "gait --speed 1e9"),
    case("gait-yaw-rate-absurd", "gait --yaw-rate 1e9"),
    case("gait-body-height-zero", "gait --body-height 0", mentions="body height"),
    case("gait-body-height-negative", "gait --body-height -0.1", mentions="body height"),
    case("gait-foot-radius-zero", "gait --foot-radius 0", mentions="foot radius"),
    case("gait-step-height-negative", "gait --step-height -0.01", mentions="step height"),
    case("gait-step-height-1m", "gait --step-height 1"),
    case("gait-rate-zero", "gait --rate 0", mentions="rate"),
    case("gait-rate-negative", "gait --rate -20", mentions="rate"),
    case("gait-cycles-zero", "gait --cycles 0", mentions="cycles"),
    case("gait-cycles-negative", "gait --cycles -1", mentions="cycles"),
    case("gait-cycles-fraction", "gait --cycles 2.5", mentions="cycles"),
    case("gait-cycles-nan", "gait --cycles nan", mentions="cycles"),
    case("gait-cycles-hex", "gait --cycles 0x10", mentions="0x10"),
    case("gait-solution-fraction", "gait --solution 1.5", mentions="1.5"),
    case("gait-positional-extra", "gait tripod", mentions="tripod"),
    # --- walk and model options ------------------------------------------------------------------------------------
    case("walk-friction-zero", f"walk {FAST} --friction 0", mentions="friction"),
    case("walk-friction-11", f"walk {FAST} --friction 11", mentions="friction"),
    case("walk-friction-nan", f"walk {FAST} --friction nan", mentions="friction"),
    case("walk-heading-nan", f"walk {FAST} --heading-deg nan", mentions="heading"),
    case("walk-duration-negative", "walk --duration -1", mentions="duration"),
    case("walk-duration-below-a-tick", "walk --duration 0.0001", mentions="duration"),
    case("walk-warmup-negative", "walk --warmup-cycles -1", mentions="warm"),
    case("walk-warmup-fraction", "walk --warmup-cycles 0.5", mentions="warm"),
    case("walk-settle-time-negative", "walk --settle-time -1", mentions="settle"),
    case("walk-settle-time-nan", "walk --settle-time nan", mentions="settle"),
    case("walk-cycles-and-duration", "walk --cycles 2 --duration 3", mentions="duration"),
    case("walk-view-without-display", f"walk {FAST} --view", mentions="display", env=(("DISPLAY", ""),)),
    case("walk-unknown-option", "walk --fly", mentions="--fly"),
    case("walk-option-without-value", "walk --cycles", mentions="--cycles"),
    case("model-without-export", "model", mentions="--export"),
    case("model-export-unknown-extension", "model --export scene.obj", mentions=".obj"),
    case("model-friction-zero", "model --export s.xml --friction 0", mentions="friction"),
    case("model-urdf-ignores-bad-terrain", "model --export robot.urdf --terrain lava", mentions="lava"),
    case("model-urdf-ignores-bad-timestep", "model --export robot.urdf --timestep 0", mentions="timestep"),
    # --- sweep options ---------------------------------------------------------------------------------------------
    case("sweep-nothing-to-sweep", "sweep", mentions="--param"),
    case("sweep-param-without-equals", "sweep --param body_height", mentions="body_height"),
    case("sweep-param-without-name", "sweep --param =1,2", mentions="parameter"),
    case("sweep-param-without-values", "sweep --param body_height=", mentions="body_height"),
    case("sweep-param-unknown", "sweep --param body_hieght=0.05", mentions="body_hieght"),
    case("sweep-param-count-zero", "sweep --param body_height=0.05:0.1:0", mentions="COUNT"),
    case("sweep-param-count-fraction", "sweep --param body_height=0.05:0.1:2.5", mentions="COUNT"),
    case("sweep-param-repeated-values", "sweep --param body_height=0.05,0.05", mentions="repeat"),
    case("sweep-param-nan", "sweep --param body_height=nan,0.05", mentions="nan"),
    case("sweep-param-gait-unknown", "sweep --param gait=wave,gallop", mentions="gallop"),
    case("sweep-param-swept-twice", "sweep --param body_height=0.05 --param body_height=0.06", mentions="twice"),
    case(
        "sweep-param-fixed-and-swept", "sweep --param body_height=0.05,0.06 --body-height 0.06", mentions="body_height"
    ),
    case("sweep-param-seed-without-rough", "sweep --param seed=1,2", mentions="seed"),
    case("sweep-workers-zero", f"{SWEEP} --workers 0", mentions="workers"),
    case("sweep-workers-negative", f"{SWEEP} --workers -2", mentions="workers"),
    case("sweep-study-file-missing", "sweep --study nothere.toml", mentions="nothere.toml"),
    case("sweep-terrain-empty-string", f"{SWEEP} --terrain ''", mentions="terrain"),
    case(
        "export-format-unknown",
        "results export --db r.sqlite --output o.xlsx --format xlsx",
        results_store("r.sqlite"),
        mentions="xlsx",
    ),
    case("export-db-missing", "results export --db nothere.sqlite --output o.csv", mentions="nothere.sqlite"),
    case("export-without-output", "results export --db r.sqlite", results_store("r.sqlite"), mentions="--output"),
    # --- the program -----------------------------------------------------------------------------------------------
    case("no-command", "", mentions="COMMAND"),
    case("unknown-command", "fly", mentions="fly"),
    case("hw-without-action", "hw", mentions="ACTION"),
]


# --- running a case ------------------------------------------------------------------------------------------------


@dataclass
class Outcome:
    status: int | None
    stdout: str
    stderr: str
    wall_s: float
    killed: str | None = None  # why it was stopped: too long, too much memory
    pids: set[int] = field(default_factory=set)


def hexgait(
    argv: Sequence[str],
    cwd: Path,
    env: dict[str, str] | None = None,
    limit: float = LIMIT,
    stdout: int | None = None,
    on_start: Callable[[subprocess.Popen], None] | None = None,
) -> Outcome:
    """Run ``python -m hexgait ARGV`` in its own session, stopped (with its children) after ``limit`` seconds or
    above :data:`MEMORY_LIMIT`. Output goes to files, not pipes, unless ``stdout`` says otherwise."""
    # PYOPENGL_PLATFORM is what importing MuJoCo here derived from MUJOCO_GL: a child derives its own, as in a shell
    environment = {**{k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}, **(env or {})}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        started = time.monotonic()
        process = subprocess.Popen(
            [sys.executable, "-m", "hexgait", *argv],
            cwd=cwd,
            env=environment,
            stdin=subprocess.DEVNULL,
            stdout=out if stdout is None else stdout,
            stderr=err,
            start_new_session=True,  # its own process group: the watch below sees, and stops, every child
        )
        killed, pids = None, set()
        try:
            if on_start is not None:
                on_start(process)
            while process.poll() is None:
                group = processes_in_group(process.pid)
                pids |= set(group)
                if time.monotonic() - started > limit:
                    killed = f"still running after {limit:g} s"
                elif sum(group.values()) > MEMORY_LIMIT:
                    killed = f"used more than {MEMORY_LIMIT / 2**30:g} GiB"
                if killed:
                    break
                time.sleep(0.1)
        finally:
            stop_group(process.pid)
            process.wait()
        wall = time.monotonic() - started
        out.seek(0)
        err.seek(0)
        return Outcome(
            None if killed else process.returncode,
            out.read().decode(errors="replace"),
            err.read().decode(errors="replace"),
            wall,
            killed,
            pids,
        )


def processes_in_group(group: int) -> dict[int, int]:
    """PID → resident bytes of the live processes of a process group."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        fields_ = proc_stat(int(entry.name))
        if fields_ and fields_[2] == str(group) and fields_[0] != "Z":
            found[int(entry.name)] = int(fields_[21]) * os.sysconf("SC_PAGE_SIZE")
    return found


def proc_stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state, ppid, pgrp, …), or None if it is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()


def stop_group(group: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(group, signal.SIGKILL)


def snapshot(folder: Path) -> dict[str, tuple[bool, int, int]]:
    """Every path under ``folder`` (links not followed): whether a folder and, for a file, its size and modification
    time."""
    entries = {}
    for path in [folder, *folder.rglob("*")]:
        try:
            info = path.lstat()
        except OSError:
            continue
        is_dir = path.is_dir() and not path.is_symlink()  # a folder's own times change with its entries: not compared
        entries[str(path.relative_to(folder))] = (True, 0, 0) if is_dir else (False, info.st_size, info.st_mtime_ns)
    return entries


def changes(before: dict, after: dict) -> list[str]:
    created = sorted(set(after) - set(before))
    removed = sorted(set(before) - set(after))
    changed = sorted(p for p in set(before) & set(after) if before[p] != after[p])
    return [
        f"{what} {', '.join(paths)}"
        for what, paths in (("left", created), ("removed", removed), ("changed", changed))
        if paths
    ]


def traceback_summary(text: str) -> str:
    """The innermost hexgait frame and the exception of a traceback, e.g. 'simulation.py:82 in steps_per_tick:
    ZeroDivisionError: float division by zero'."""
    lines = text.strip().splitlines()
    frames = [
        line.strip()
        for line in lines
        if line.strip().startswith("File ") and "/hexgait/" in line and "site-packages" not in line
    ]
    where = ""
    if frames:
        file_, line, function = frames[-1].split(", ")[:3]
        name = Path(file_.split('"')[1]).name
        where = f"{name}:{line.removeprefix('line ')} {function}: "
    return where + (lines[-1] if lines else "")


def tail(text: str, lines: int = 2) -> str:
    return " / ".join(text.strip().splitlines()[-lines:])[-400:]


def _words(text: str) -> str:
    """Text compared by its words: the dashes of an option and the underscores of a parameter are spaces, case is
    ignored ("--duty-factor" and "duty_factor" say "duty factor"); a minus sign before a digit stays."""
    return re.sub(r"[-_]+(?=[a-z])", " ", text.lower())


def problems_of(expected: Case, outcome: Outcome, before: dict, after: dict) -> list[str]:
    """Everything the outcome does against the case's rule, first the worst."""
    problems = []
    output = outcome.stdout + outcome.stderr
    if outcome.killed:
        problems.append(f"{outcome.killed} (hang)")
    if "Traceback" in output:
        problems.append(f"traceback: {traceback_summary(outcome.stderr or outcome.stdout)}")
    elif outcome.status is not None and outcome.status != expected.status:
        problems.append(f"exit {outcome.status} instead of {expected.status}")
    lines = outcome.stderr.strip().splitlines()
    if expected.status == 0:
        if any(line.startswith("error:") for line in lines):
            problems.append(f"refused: {tail(outcome.stderr)}")
    elif not outcome.killed and "Traceback" not in output:
        if len(lines) != 1 or not lines[0].startswith("error:"):
            problems.append(f"stderr is not one 'error:' line but {len(lines)} lines: {tail(outcome.stderr)}")
        else:
            missing = [m for m in expected.mentions if _words(m) not in _words(lines[0])]
            present = [f for f in expected.forbids if _words(f) in _words(lines[0])]
            if missing:
                problems.append(f"message does not name {missing}: {lines[0]}")
            if present:
                problems.append(f"message says {present}: {lines[0]}")
    if expected.clean:
        problems += changes(before, after)
    return problems


@pytest.mark.parametrize("bad", CASES)
def test_bad_invocation(bad: Case, tmp_path: Path) -> None:
    for setup in bad.setup:
        setup(tmp_path)
    before = snapshot(tmp_path)
    outcome = hexgait(shlex.split(bad.argv), tmp_path, dict(bad.env), bad.limit)
    problems = problems_of(bad, outcome, before, snapshot(tmp_path))
    assert not problems, f"hexgait {bad.argv}: " + "; ".join(problems) + f" [{outcome.wall_s:.1f} s]"


# --- standard output closed or full: exit quietly, or with one line ------------------------------------------------

CLOSED_STDOUT = [
    pytest.param("gait --json", 10, id="gait-json-head-c-10"),
    pytest.param("gait --gait tripod --cycles 20", 10, id="gait-text-head-c-10"),
    pytest.param(f"walk {FAST} --json", 0, id="walk-json-reader-gone"),  # `| true`: closed before a byte is written
    pytest.param("--help", 10, id="help-head-c-10"),
    pytest.param("gait --json", None, id="gait-json-to-dev-full"),
    pytest.param("robot --json", None, id="robot-json-to-dev-full"),
    pytest.param("robot", None, id="robot-text-to-dev-full"),
    pytest.param("ik 0.22,-0.03,-0.1 --leg RM", None, id="ik-to-dev-full"),
    pytest.param(f"walk {FAST}", None, id="walk-text-to-dev-full"),
    pytest.param("--version", None, id="version-to-dev-full"),
    pytest.param("--help", None, id="help-to-dev-full"),
]


@pytest.mark.parametrize(("argv", "head"), CLOSED_STDOUT)
def test_closed_or_full_stdout(argv: str, head: int | None, tmp_path: Path) -> None:
    """`hexgait … | head -c N` (the reader leaves after N bytes; a small output may be written whole before, so the
    cases that must meet a closed pipe print more than a pipe holds, or find it closed from the start) or
    `hexgait … > /dev/full`."""
    if head is None:
        with open("/dev/full", "w") as full:
            outcome = hexgait(shlex.split(argv), tmp_path, stdout=full.fileno())
    else:
        outcome = hexgait(
            shlex.split(argv),
            tmp_path,
            stdout=subprocess.PIPE,
            on_start=lambda process: (process.stdout.read(head), process.stdout.close()),
        )
    lines = outcome.stderr.strip().splitlines()
    problems = []
    if outcome.killed:
        problems.append(outcome.killed)
    if "Traceback" in outcome.stderr:
        problems.append(f"traceback: {traceback_summary(outcome.stderr)}")
    if outcome.status not in (0, 1):
        problems.append(f"exit {outcome.status} instead of 0 or 1")
    if len(lines) > 1 or (lines and not lines[0].startswith("error:")):
        problems.append(f"stderr has {len(lines)} lines: {tail(outcome.stderr)}")
    assert not problems, f"hexgait {argv}: " + "; ".join(problems)


# --- numbers that cannot be right are flagged, not printed as results ----------------------------------------------


def test_walk_at_a_coarse_timestep_is_refused_or_flagged(tmp_path: Path) -> None:
    """At 0.01 s the Σ RMS power is many times that at the default step: refuse it, or warn on stderr."""
    outcome = hexgait(["walk", "--timestep", "0.01"], tmp_path)
    lines = outcome.stderr.strip().splitlines()
    assert not outcome.killed and "Traceback" not in outcome.stderr, tail(outcome.stderr)
    refused = outcome.status == 2 and len(lines) == 1 and lines[0].startswith("error:")
    flagged = outcome.status == 0 and any(line.startswith("warning:") and "timestep" in line for line in lines)
    assert refused or flagged, f"exit {outcome.status}, printed as a result: {tail(outcome.stdout, 3)}"


def test_walk_off_a_steep_slope_is_a_fall_or_an_error(tmp_path: Path) -> None:
    """On slope:89 the robot slides off the plane: that is a fall (or an error), never `fell: false`."""
    outcome = hexgait(["walk", "--terrain", "slope:89", "--json"], tmp_path)
    lines = outcome.stderr.strip().splitlines()
    assert not outcome.killed and "Traceback" not in outcome.stderr, tail(outcome.stderr)
    if outcome.status == 2:
        assert len(lines) == 1 and lines[0].startswith("error:"), outcome.stderr
        return
    assert outcome.status == 0, outcome.stderr
    metrics = json.loads(outcome.stdout)
    assert metrics["fell"], f"fell false after sliding {metrics['distance_m']:.1f} m"


# --- an output named without its extension: refused, or reported under its real name -------------------------------

NO_EXTENSION = [
    pytest.param("gait --plot gaitplot", id="gait-plot-without-png"),
    pytest.param(f"walk {FAST} --plot walkplot", id="walk-plot-without-png"),
    pytest.param(f"walk {FAST} --record walkrecord", id="walk-record-without-npz"),
]


@pytest.mark.parametrize("argv", NO_EXTENSION)
def test_output_without_extension_is_refused_or_named(argv: str, tmp_path: Path) -> None:
    before = snapshot(tmp_path)
    outcome = hexgait(shlex.split(argv), tmp_path)
    written = sorted(set(snapshot(tmp_path)) - set(before))
    lines = outcome.stderr.strip().splitlines()
    assert not outcome.killed and "Traceback" not in outcome.stderr, tail(outcome.stderr)
    if outcome.status == 2:
        assert len(lines) == 1 and lines[0].startswith("error:") and not written, (outcome.stderr, written)
        return
    assert outcome.status == 0 and written, outcome.stderr
    unnamed = [name for name in written if name not in outcome.stdout.split()]
    assert not unnamed, f"wrote {unnamed} but said: {tail(outcome.stdout, 1)}"


# --- SIGKILL of a sweep's main process leaves no pool worker running -----------------------------------------------


def test_sigkill_of_a_sweep_leaves_no_worker_running(tmp_path: Path) -> None:
    # closed-loop walks: not on threads in the sweep's process, but run by the pool's processes, each long enough to
    # be running when the main process is killed
    argv = ["sweep", "--param", "friction=0.5:1.0:10", "--servo", "mx106", "--duration", "60", "--workers", "2"]
    argv += ["--controller", "reactive"]
    argv += ["--db", "s.sqlite"]
    seen: dict[int, str] = {}  # pid → start time, so that a reused pid is not taken for a survivor

    def kill_main_once_workers_run(process: subprocess.Popen) -> None:
        deadline = time.monotonic() + 60
        first_seen = None
        while time.monotonic() < deadline and process.poll() is None:
            for pid in processes_in_group(process.pid):
                stat = proc_stat(pid)
                if pid != process.pid and stat and stat[1] == str(process.pid):
                    seen.setdefault(pid, stat[19])
            if seen and first_seen is None:
                first_seen = time.monotonic()
            if first_seen is not None and time.monotonic() - first_seen > 5:  # imported, and simulating a point
                os.kill(process.pid, signal.SIGKILL)
                return
            time.sleep(0.2)

    survivors: list[int] = []

    def survivors_after(process: subprocess.Popen) -> None:
        kill_main_once_workers_run(process)
        process.wait()
        for _ in range(50):  # 10 s to notice that the main process is gone
            survivors[:] = [p for p, start in seen.items() if (s := proc_stat(p)) and s[19] == start and s[0] != "Z"]
            if not survivors:
                return
            time.sleep(0.2)

    hexgait(argv, tmp_path, limit=90, on_start=survivors_after)  # stops the whole group when it returns
    assert seen, "the sweep started no worker process"
    assert not survivors, (
        f"{len(survivors)} of {len(seen)} child processes (pool workers, resource tracker) outlived the main process"
    )
