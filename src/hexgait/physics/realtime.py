"""The robot on its terrain in MuJoCo, run against the host clock: the body behind the physics-backed bus emulator.

A thread of its own advances a :class:`~hexgait.physics.simulation.PhysicsSession` one physics step at a time (the
session's control tick is one physics step), each step when the host clock (``time.monotonic``) is due for it, so
the simulated time trails the host's by less than a step. Between steps any thread may command a joint or read it:

- a command is a position target, approached at most at a speed (a servo's profile; infinite: at once), and a
  torque cap: the actuator's force range becomes ±min(the servo law's own limit, the cap), so a cap of 0 leaves the
  joint limp — no motor torque at all, only the joint's friction and the rotor's reflected inertia, and a
  controller's integral state (if its law has one) held at 0;
- a reading is the joint's angle, speed and actuator torque after the last step.

Every joint starts limp (the servos' torque is off from the factory) with its target where it stands, the robot set
down in the controller's standing stance as a walk is: it sinks to its belly until its servos hold it. A simulation
that falls more than ``max_lag`` behind the host clock, or diverges, stops; :attr:`RealTimeRobot.failure` says why.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import replace

import numpy as np

from hexgait.controllers.registry import make_controller
from hexgait.description import JOINTS, RobotDescription
from hexgait.errors import HexgaitError
from hexgait.physics.sensing import recording
from hexgait.physics.simulation import DivergenceError, PhysicsSession
from hexgait.recording import Recording
from hexgait.settings import WalkSettings

_CHUNK_STEPS = 4000  # physics steps recorded per block of memory (10 s at 2.5 ms)


class RealTimeRobot:
    """The robot of ``settings`` (terrain, servo law, friction, timestep; the gait gives only the standing stance)
    simulated in real time from :meth:`start` to :meth:`stop`, unless it falls more than ``max_lag`` s behind the
    host clock; with ``record``, every physics step is kept for :meth:`recording` (about 1.8 kB a step: 40 MB a
    minute at the mx106 law's 2.5 ms step). Joints are indexed in :data:`~hexgait.description.JOINTS` order. Use it
    as a context manager.

    Attributes:
        timestep: the physics step, s.
        failure: why the simulation stopped before :meth:`stop` (None while it runs, or after a clean stop).
    """

    def __init__(
        self,
        robot: RobotDescription,
        settings: WalkSettings,
        max_lag: float,
        record: bool = False,
    ) -> None:
        if not (math.isfinite(max_lag) and max_lag > 0):
            raise HexgaitError(f"max lag {max_lag * 1000:g} ms: must be a finite number > 0")
        self.timestep = settings.physics_timestep
        self.max_lag = max_lag
        self.failure: str | None = None
        stepwise = replace(settings, gait=replace(settings.gait, rate=1.0 / self.timestep))
        self._session = PhysicsSession(robot, stepwise)
        self._session.place(make_controller(settings.controller, robot, settings.gait).stance())
        scene = self._session.scene
        model = scene.model
        # the columns of sensordata that hold each joint's angle, speed and actuator torque, (3, 24)
        self._columns = np.array(
            [[scene.sensors[f"{kind}_{j}"].start for j in JOINTS] for kind in ("q", "omega", "tau")]
        )
        self._law_limit = model.actuator_forcerange[:, 1].copy()  # N·m: the servo law's own saturation
        # the actuator each activation (a controller's integral) belongs to: held at 0 while it is limp
        self._owner = np.repeat(np.arange(model.nu), model.actuator_actnum)  # MuJoCo numbers them in actuator order
        self._state = self._session.sensordata[self._columns]
        self._goal = self._state[0].copy()  # rad
        self._target = self._goal.copy()  # rad: where the actuators are driven this step
        self._speed = np.full(model.nu, math.inf)  # rad/s: how fast the target may approach the goal
        self._cap = np.zeros(model.nu)  # N·m: every joint limp
        self._steps = 0
        self._record = record
        # per recorded step: sensordata, qpos, target; in blocks, which the garbage collector has no need to visit
        self._widths = np.cumsum([model.nsensordata, model.nq, model.nu])
        self._blocks: list[np.ndarray] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="real-time-physics", daemon=True)

    def __enter__(self) -> RealTimeRobot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self) -> RealTimeRobot:
        """Start the clock: from now on the simulation keeps up with the host's."""
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the simulation (the state and the record stay readable)."""
        if self._stop.is_set():
            return
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
        self._session.close()

    @property
    def elapsed(self) -> float:
        """Simulated time since :meth:`start`, s."""
        return self._steps * self.timestep

    def command(self, joint: int, goal: float, speed: float, torque: float) -> None:
        """Drive ``joint`` toward ``goal`` (rad) at most at ``speed`` (rad/s, > 0; inf: at once) with at most
        ``torque`` (N·m, >= 0; 0: limp) from the next step on."""
        with self._lock:
            self._goal[joint], self._speed[joint], self._cap[joint] = goal, speed, torque

    def state(self, joint: int) -> tuple[float, float, float]:
        """The angle (rad), speed (rad/s) and actuator torque (N·m) of ``joint`` after the last step."""
        with self._lock:
            q, omega, tau = self._state[:, joint]
        return float(q), float(omega), float(tau)

    def recording(self) -> Recording | None:
        """Every physics step since :meth:`start` as a walk's recording (rate: one target per step; no planned
        contacts, none being known); None without ``record`` or before the first step. Call it after :meth:`stop`."""
        if not self._steps or not self._record:
            return None
        rows = np.concatenate(self._blocks)[: self._steps]
        sensordata, qpos, targets = np.split(rows, self._widths[:-1], axis=1)
        planned = np.zeros((len(rows), 6), dtype=bool)
        return recording(self._session.scene, 1.0 / self.timestep, 0, sensordata, qpos, targets, planned)

    def _run(self) -> None:
        started = time.monotonic()
        while not self._stop.is_set():
            late = time.monotonic() - started - (self._steps + 1) * self.timestep  # past the next step's moment
            if late > self.max_lag:
                self.failure = (
                    f"the simulation fell {late * 1000:.0f} ms behind the host clock {self.elapsed:.1f} s into the "
                    f"emulation (at most {self.max_lag * 1000:g} ms): this machine cannot run it in real time now"
                )
                return
            if late < 0:
                self._stop.wait(-late)
                continue
            try:
                self._step()
            except DivergenceError as exc:
                self.failure = str(exc)
                return

    def _step(self) -> None:
        model, data = self._session.scene.model, self._session.data
        with self._lock:
            reach = self._speed * self.timestep
            self._target += np.clip(self._goal - self._target, -reach, reach)
            target = self._target.copy()
            limit = np.minimum(self._law_limit, self._cap)
        model.actuator_forcerange[:, 0], model.actuator_forcerange[:, 1] = -limit, limit
        data.act[limit[self._owner] == 0] = 0.0
        sensordata, qpos = self._session.advance(target[None], self._steps)
        state = sensordata[-1][self._columns]
        with self._lock:
            self._state = state
        if self._record:
            self._keep(sensordata[-1], qpos[-1], target)
        self._steps += 1

    def _keep(self, sensordata: np.ndarray, qpos: np.ndarray, target: np.ndarray) -> None:
        row = self._steps % _CHUNK_STEPS
        if row == 0:
            self._blocks.append(np.empty((_CHUNK_STEPS, self._widths[-1])))
        np.concatenate((sensordata, qpos, target), out=self._blocks[-1][row])
