"""The bus emulator with a body: its 24 servos are the simulated robot's actuators, in real time.

Through ROBOTIS's SDK, against the emulator in-process (what the servos report, what Torque Enable, Torque Limit,
Goal Current and the speed profiles do to the simulated robot, a bus too slow for the walk) and, end to end,
`hexgait hw walk` against `hexgait hw emulate --physics` in a process of its own: the walk it makes the simulated
robot walk, and the faults that must still leave it limp.
"""

import json
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("dynamixel_sdk")

from emulated_bus import RETRIES, servo_ids
from hexgait.controllers.fixed import FixedGait
from hexgait.controllers.reflexes import EVENTS
from hexgait.errors import HexgaitError
from hexgait.gait import GaitParameters
from hexgait.hardware.backend import DynamixelBackend
from hexgait.hardware.bus import ServoBus
from hexgait.hardware.emulator import BusEmulator
from hexgait.hardware.plant import Body
from hexgait.hardware.walker import WalkFault, run_hardware_walk
from hexgait.hardware.wire import Wire
from hexgait.metrics import compute_metrics
from hexgait.mx106 import CURRENT_UNIT_P2, LOAD_FULL_SCALE_P1, TICKS_PER_RAD
from hexgait.physics.realtime import RealTimeRobot
from hexgait.recording import load_recording
from hexgait.replay import read_recording
from hexgait.scenario import gait_parameters, walk_settings
from hexgait.walk import simulate_walk

pytestmark = pytest.mark.usefixtures("prompt_emulator")

CALM = 2.0  # s the simulation may trail the host clock, or a tick its moment: a busy test machine is not a slow one
FAST_GAIT = {"cycle_time": 1.2, "speed": 0.04}  # 2 cycles: 2.4 s of gait, in real time
STAND = 1.5  # s for the servos to lift the robot from its belly to the stance


class _Bench:
    """The simulated robot, the emulated bus on it and the driver's bus, in this process."""

    def __init__(self, robot, protocol):
        self.robot = robot
        self.stance = FixedGait(robot, GaitParameters()).stance().q.ravel()
        self.world = RealTimeRobot(robot, walk_settings({"servo": "mx106"}), CALM, record=True).start()
        self.emulator = BusEmulator(servo_ids(robot), protocol, body=Body(robot, self.world)).start()
        self.bus = ServoBus(self.emulator.device, protocol, retries=RETRIES)
        self.backend = DynamixelBackend(robot, self.bus)
        self.stopped = False

    def stand(self):
        """Goals at the standing stance, torque on, and the time to stand up."""
        self.backend.send(self.backend.goal_ticks(self.stance))
        self.backend.set_torque(True)
        time.sleep(STAND)

    def stop(self):
        """The recording of everything simulated."""
        self.stopped = True
        self.bus.close()
        self.emulator.stop()
        self.world.stop()
        assert self.world.failure is None, self.world.failure
        return self.world.recording()


@pytest.fixture(params=[1, 2], ids=["protocol-1", "protocol-2"])
def bench(robot, request):
    bench = _Bench(robot, request.param)
    yield bench
    if not bench.stopped:
        bench.stop()


def _sample(recording, t):
    """The index of the sample at simulated time ``t``."""
    return int(np.searchsorted(recording.t, t))


def _sample_at(bench, t):
    """The index of the physics step at simulated time ``t`` (the recording keeps every step from the start)."""
    return round(t / bench.world.timestep)


def test_torque_off_makes_the_simulated_robot_lose_its_stance(bench):
    time.sleep(1.0)
    lying = bench.world.elapsed
    bench.stand()
    standing = bench.world.elapsed
    bench.backend.set_torque(False)
    time.sleep(1.0)
    recording = bench.stop()
    body_on_ground = recording.body_ground_contacts > 0
    at_start, stood, end = _sample(recording, lying), _sample(recording, standing), -1
    # fresh servos (torque off) let the robot sink onto its belly; holding the stance lifts it; off again, it falls
    assert body_on_ground[at_start] and not body_on_ground[stood] and body_on_ground[end]
    assert np.all(recording.tau[at_start] == 0) and np.all(recording.tau[end] == 0)  # limp: no motor torque at all
    assert np.all(recording.tau[stood] != 0)
    height = recording.body_pos[:, 2]
    assert height[stood] > height[end] + 0.5 * bench.robot.legs[0].lengths[3]  # it fell by more than half a tarsus


def test_the_servos_report_the_simulated_joints_in_their_protocol_units(bench):
    bench.stand()
    ids = servo_ids(bench.robot)
    before = np.array([bench.world.state(k) for k in range(24)])
    read = bench.backend.read(wait=0.5)
    after = np.array([bench.world.state(k) for k in range(24)])
    # the bus read falls between the two looks at the simulation, to within a servo's resolution
    servo = bench.robot.servo
    p1 = bench.bus.protocol == 1
    unit = servo.stall_torque / LOAD_FULL_SCALE_P1 if p1 else servo.torque_constant * CURRENT_UNIT_P2  # N·m a unit
    for reading, column, resolution in ((read.q, 0, 1 / TICKS_PER_RAD), (read.tau, 2, unit)):
        low = np.minimum(before[:, column], after[:, column]) - resolution
        high = np.maximum(before[:, column], after[:, column]) + resolution
        assert np.all((low <= reading) & (reading <= high)), (reading, before[:, column], after[:, column])
    assert np.abs(read.tau).max() > 10 * unit  # the legs carry the body: a load to report
    voltage = "present_voltage" if bench.bus.protocol == 1 else "present_input_voltage"
    assert bench.bus.read(ids[0], voltage) == round(servo.voltage * 10)  # the datasheet's supply, 0.1 V units
    assert read.temperature.tolist() == [35.0] * 24  # not modelled: the control table's power-on value
    bench.stop()


def test_a_torque_limit_written_over_the_bus_caps_the_simulated_torque(bench):
    bench.stand()
    loaded = int(np.argmax([abs(bench.world.state(k)[2]) for k in range(24)]))
    servo_id = servo_ids(bench.robot)[loaded]
    full = abs(bench.world.state(loaded)[2])
    if bench.bus.protocol == 1:  # Torque Limit: a share of the maximum (stall) torque, 1,023 at 100 %
        units = 40
        cap = units / LOAD_FULL_SCALE_P1 * bench.robot.servo.stall_torque
        bench.bus.sync_write("torque_limit", {servo_id: units})
    else:  # Current-based Position Control: Goal Current through the torque constant (Operating Mode is EEPROM)
        units = 60
        cap = units * CURRENT_UNIT_P2 * bench.robot.servo.torque_constant
        bench.bus.sync_write("torque_enable", {servo_id: 0})
        bench.bus.sync_write("operating_mode", {servo_id: 5})
        bench.bus.sync_write("goal_current", {servo_id: units})
        bench.bus.sync_write("torque_enable", {servo_id: 1})
    capped_from = bench.world.elapsed + 0.1  # the writes are through by then
    time.sleep(0.6)
    torque = np.abs(bench.stop().tau[_sample_at(bench, capped_from) :, loaded])
    assert cap < full  # the cap binds: the joint gives way under the load, the actuator saturated at the cap
    assert torque.max() == pytest.approx(cap, rel=1e-9) and np.all(torque <= cap * (1 + 1e-12))


@pytest.mark.parametrize(
    ("protocol", "item", "units", "rpm_per_unit"), [(1, "moving_speed", 20, 0.114), (2, "profile_velocity", 10, 0.229)]
)
def test_a_profile_speed_slows_the_simulated_joint(robot, protocol, item, units, rpm_per_unit):
    bench = _Bench(robot, protocol)
    bench.stand()
    coxa, servo_id = 0, servo_ids(robot)[0]  # a coxa swings horizontally: its load is small
    start = bench.world.state(coxa)[0]
    speed = units * rpm_per_unit * 2 * np.pi / 60  # rad/s
    bench.bus.sync_write(item, {servo_id: units})
    goals = bench.stance.copy()
    goals[coxa] += 0.3
    began = bench.world.elapsed
    bench.backend.send(bench.backend.goal_ticks(goals))
    time.sleep(1.0)
    moved, elapsed = abs(bench.world.state(coxa)[0] - start), bench.world.elapsed - began
    bench.stop()
    # at most the profile's speed (the servo follows its target with a lag), and well short of the 0.3 rad step
    assert 0.5 * speed * elapsed < moved < speed * elapsed + 0.01 < 0.3


def test_a_bus_too_slow_for_the_rate_is_refused_before_anything_moves(robot):
    # at 57,600 bit/s a state read (Protocol 1.0: a Bulk Read of 7 + 3 × 24 bytes, 24 replies of 6 + 8 bytes) is
    # 415 bytes, 72 ms on the wire: more than a 20 Hz period, and no host can make it shorter
    wire = (7 + 3 * 24 + 24 * (6 + 8)) * 10 / 57600
    with BusEmulator(servo_ids(robot), 1, baud=57600) as emulator:
        bus = ServoBus(emulator.device, 1, retries=RETRIES)
        with pytest.raises(
            WalkFault, match=r"^the bus is too slow for 20 Hz: reading the state .* takes (\d+) ms"
        ) as f:
            run_hardware_walk(robot, GaitParameters(), bus, homing_speed=4.0, late_budget=0.5)
        bus.close()
        assert str(f.value).endswith("nothing was moved") and emulator.goal_log == []
    assert int(re.match(r".* takes (\d+) ms", str(f.value))[1]) >= round(wire * 1000)


def test_the_wire_carries_one_packet_at_a_time():
    wire = Wire(1_000_000)
    assert wire.carry(10, 1.0) == pytest.approx(1.0001)  # 10 bytes × 10 bits at 1 Mbit/s
    assert wire.carry(14, 1.0) == pytest.approx(1.00024)  # ready earlier, but the line was busy
    assert wire.carry(6, 2.0) == pytest.approx(2.00006)  # the line free again
    with pytest.raises(HexgaitError, match="baud rate -5"):
        Wire(-5)


# --- end to end: `hexgait hw emulate --physics` in its own process, `hexgait hw walk` against it --------------------


class Emulator:
    """`hexgait hw emulate --physics` in its own process; ``device`` is the first line it prints."""

    def __init__(self, *options):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "hexgait", "hw", "emulate", "--physics", "--max-lag", str(CALM * 1000), *options],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.device = self.process.stdout.readline().strip()
        assert self.device.startswith("/dev/"), self.process.communicate()[1]

    def stop(self):
        """Ctrl-C: the status and standard error."""
        self.process.send_signal(signal.SIGINT)
        _out, err = self.process.communicate(timeout=60)
        return self.process.returncode, err

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.stop()


def _hw_walk(device, protocol, *options):
    walker = subprocess.run(
        [
            sys.executable,
            "-m",
            "hexgait",
            "hw",
            "walk",
            "--port",
            device,
            "--protocol",
            str(protocol),
            "--homing-speed",
            "4",
            "--retries",
            str(RETRIES),
            *options,
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "Traceback" not in walker.stdout + walker.stderr, walker.stderr
    return walker


def _walk_on_simulated_robot(protocol, emulator_options, walk_options, linger=0.0):
    """`hw walk` against a fresh `hw emulate --physics`: the walker and the emulator's status and standard error. A
    start refused because a reply came later than the SDK waits — a busy test machine, not the emulator: the walker
    refuses it as it must — is tried again, with a fresh emulator, up to three times. The emulator runs ``linger`` s
    after the walker's end (a released robot takes a moment to fall)."""
    for _ in range(3):
        with Emulator("--protocol", str(protocol), *emulator_options) as emulator:
            walker = _hw_walk(emulator.device, protocol, *walk_options)
            time.sleep(linger)
            status, err = emulator.stop()
        late = "answer too late" in walker.stderr or "the bus is too slow" in walker.stderr
        if not (late and walker.stderr.rstrip().endswith("nothing was moved")):
            break
    return walker, status, err


def _gait_options(params, cycles):
    options = [item for name, value in params.items() for item in (f"--{name.replace('_', '-')}", str(value))]
    return [*options, "--cycles", str(cycles)]


@pytest.mark.parametrize("protocol", [1, 2])
def test_a_fixed_walk_moves_the_simulated_robot_as_the_simulation_walks_it(robot, tmp_path, protocol):
    record = tmp_path / "emulated.npz"
    walk = ["--late-budget", str(CALM * 1000), *_gait_options(FAST_GAIT, 2)]  # the rate is not what is tested
    walker, status, err = _walk_on_simulated_robot(protocol, ["--record", str(record)], walk)
    assert walker.returncode == 0 and "stopped: finished" in walker.stdout, walker.stderr
    assert status == 0, err
    walk = read_recording(record)  # the checked reading of `hexgait view` and `hexgait replay`
    assert walk.simulated and walk.settings.servo == "mx106" and walk.meta["emulator"]["protocol"] == protocol
    gait = gait_parameters(FAST_GAIT)
    distance = compute_metrics(walk.recording, robot, gait).distance_m
    one_cycle = simulate_walk(robot, walk_settings({**FAST_GAIT, "servo": "mx106", "cycles": 1})).metrics
    simulated = simulate_walk(robot, walk_settings({**FAST_GAIT, "servo": "mx106", "cycles": 2})).metrics
    # The simulated walk starts from the stance the robot is set down in; over the bus, from the stance its servos
    # lifted it into from its belly. After a cycle every foot has been set down anew and the start is forgotten, so
    # the two may differ by what a first cycle loses to slipping, no more.
    slip = one_cycle.commanded_distance_m - one_cycle.distance_m
    assert distance == pytest.approx(simulated.distance_m, abs=slip)


@pytest.mark.parametrize("protocol", [1, 2])
def test_a_reactive_walk_senses_the_simulated_robot_over_the_bus_and_reports_its_reflexes(robot, tmp_path, protocol):
    emulated, log = tmp_path / "emulated.npz", tmp_path / "log.npz"
    walk = ["--controller", "reactive", "--late-budget", str(CALM * 1000), "--json", "--record", str(log)]
    walker, status, err = _walk_on_simulated_robot(
        protocol, ["--record", str(emulated)], [*walk, *_gait_options(FAST_GAIT, 1)]
    )
    assert walker.returncode == 0, walker.stderr
    assert status == 0, err
    result = json.loads(walker.stdout)
    assert result["stop_reason"] == "finished" and result["controller"] == "reactive"
    reflexes = {name.removeprefix("reflex_"): count for name, count in result.items() if name.startswith("reflex_")}
    assert sorted(reflexes) == sorted(EVENTS)
    sent, meta = load_recording(log)
    assert meta["reflexes"] == reflexes and meta["settings"]["controller"] == "reactive"
    assert len(sent.t) == round(FAST_GAIT["cycle_time"] * sent.rate) and not np.isnan(sent.q).any()  # read every tick
    body, body_meta = load_recording(emulated)
    assert set(body_meta["emulator"]["torque_enable"].values()) == {1}  # --on-exit hold
    metrics = compute_metrics(body, robot, gait_parameters(FAST_GAIT))
    # it walked the simulated robot forward, and it stands at the end: its belly, down at the start, is up
    assert metrics.distance_m > 0.25 * FAST_GAIT["speed"] * FAST_GAIT["cycle_time"]
    assert body.body_ground_contacts.max() > 0 and body.body_ground_contacts[-1] == 0


@pytest.mark.parametrize(
    ("protocol", "controller", "fault", "told"),
    [
        (1, "fixed", ("--silent-after", "3"), "the release (torque off) was sent but cannot be verified"),
        (2, "fixed", ("--overload", "3@3"), "servos released (torque off, verified on all 24)"),
        (2, "reactive", ("--silent-after", "4"), "the release (torque off) was sent but cannot be verified"),
        (1, "reactive", ("--overload", "3@4"), "servos released (torque off, verified on all 24)"),
    ],
    ids=["silence", "overload", "reactive-silence", "reactive-overload"],
)
def test_a_fault_mid_walk_leaves_the_simulated_robot_limp(tmp_path, protocol, controller, fault, told):
    record = tmp_path / "emulated.npz"
    # the silent bus is given up after 5 tries of (a period + the late budget) each; the reactive controller's robot
    # stands a second still before its gait, so its faults come a second later
    walk = ["--controller", controller, "--on-exit", "release", "--late-budget", "500", *_gait_options(FAST_GAIT, 4)]
    walker, status, err = _walk_on_simulated_robot(protocol, ["--record", str(record), *fault], walk, linger=1.0)
    errors = [line for line in walker.stderr.splitlines() if line.startswith("error:")]
    assert walker.returncode == 1 and len(errors) == 1, walker.stderr
    assert "the walk stopped at tick" in errors[0] and told in errors[0]
    assert status == 0, err
    recording, meta = load_recording(record)
    assert set(meta["emulator"]["torque_enable"].values()) == {0}  # what the servos hold
    assert np.all(recording.tau[-1] == 0) and recording.body_ground_contacts[-1] > 0  # limp, the body down


def test_a_simulation_that_cannot_keep_up_stops_and_the_bus_falls_silent():
    # a bound below the scheduler's wake-up time: the first physics step is already too late
    process = subprocess.Popen(
        [sys.executable, "-m", "hexgait", "hw", "emulate", "--physics", "--max-lag", "0.001"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    device = process.stdout.readline().strip()
    bus = ServoBus(device, 1, retries=1)
    assert bus.ping(1) is None  # silent
    bus.close()
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=60)
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert process.returncode == 1 and len(errors) == 1 and "behind the host clock" in errors[0], err
    assert "the bus is silent" in err


def test_the_recording_names_what_it_was_made_with(tmp_path):
    record = tmp_path / "emulated.npz"
    with Emulator("--terrain", "slope:5", "--record", str(record)) as emulator:
        time.sleep(0.5)
        status, err = emulator.stop()
    assert status == 0, err
    recording, meta = load_recording(record)
    assert meta["settings"]["terrain"] == "slope:5" and meta["settings"]["servo"] == "mx106"
    assert recording.source == "simulation" and recording.dt == pytest.approx(0.0025) and len(recording.t) > 100
    assert meta["emulator"]["stop_reason"] == "signal"
