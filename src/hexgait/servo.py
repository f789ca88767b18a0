"""Servo models: how a joint turns its position target into torque, as native MuJoCo actuators.

Both models are MuJoCo ``dcmotor`` actuators with their on-board PID controller, so the whole servo loop runs
inside MuJoCo at the physics rate; Python only changes the position targets at the control rate.

``coppeliasim`` — the paper's. CoppeliaSim's joint controller computes, each dynamics step, the PID output
u = Kp e + Ki Σe + Kd Δe, divides it by the dynamics step 0.005 s to get a target speed v*, clips v* to the speed
limit and drives the joint toward v* with at most the torque limit. Here the sum over 5 ms steps is the time
integral divided by 0.005 s, so v* = (Kp/0.005) e + (Ki/0.005²) ∫e dt − Kd ω. A dcmotor with K = 1 V·s/rad,
R = 1/G Ω and controller gains (G Kp/0.005, G Ki/0.005², G (1 + Kd)) drives the "voltage" v = v* exactly; its
voltage clamp Vmax = speed limit clips v*, and its torque G (clip(v*) − ω) is saturated at the torque limit. G is
the stiffness of the velocity loop, chosen per joint so that it reaches its target speed within one 5 ms step, as
CoppeliaSim's constraint-based motor does, for the reflected rotor inertia plus the inertia of the links it moves
(leg held straight). A stiffer loop only resolves at a much smaller physics step (docs/physics.md).

``mx106`` — an electrical model of the real servo: a dcmotor whose torque–speed line passes through the
datasheet's stall torque and no-load speed at its supply voltage, driven like the MX-106 firmware in voltage mode:
v = Kp_v e clamped to the supply, with Kp_v from the firmware P gain (K_P = P/8 PWM units per tick, 885 units
= full supply, 4096 ticks per turn). In torque space that is kp = Kp_v K/R and a back-EMF damping K²/R. The
output is saturated at the description's torque limit.

Electrical power (both models): with Kt = stall torque / stall current and R = supply / stall current at the
output shaft, and Ke = supply / no-load speed, a joint torque τ at speed ω draws I = τ/Kt and P = I² R + Ke I ω.
Kt/Ke is the gearbox efficiency these datasheet figures imply (0.63 for the MX-106).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hexgait.description import Servo
from hexgait.errors import HexgaitError

SERVO_MODELS = ("coppeliasim", "mx106")

COPPELIASIM_DYNAMICS_STEP = 0.005  # s: the step CoppeliaSim divides its PID output by
TICKS_PER_TURN = 4096  # MX-106 encoder resolution
FIRMWARE_PWM_FULL_SCALE = 885  # MX-series PWM units at full supply voltage


def check_servo_model(name: str) -> str:
    """The name, if it is a servo model; otherwise an error naming the valid ones."""
    if name not in SERVO_MODELS:
        raise HexgaitError(f"servo model {name!r} does not exist; available: {', '.join(SERVO_MODELS)}")
    return name


def add_servo(
    spec: mujoco.MjSpec, name: str, joint: str, servo: Servo, model: str, load_inertia: float
) -> mujoco.MjsActuator:
    """Add one joint's servo, of the given model, as a position-commanded dcmotor actuator.

    ``load_inertia`` (kg·m², rotor excluded) is the inertia the joint moves by itself; it sets the stiffness of the
    ``coppeliasim`` velocity loop.
    """
    actuator = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    if check_servo_model(model) == "coppeliasim":
        gain = velocity_loop_gain(servo, load_inertia)
        actuator.set_to_dcmotor(
            motorconst=[1.0, 1.0],
            resistance=1.0 / gain,
            saturation=[servo.torque_limit, 0.0, 0.0],
            controller=[
                gain * servo.kp / COPPELIASIM_DYNAMICS_STEP,
                gain * servo.ki / COPPELIASIM_DYNAMICS_STEP**2,
                gain * (1.0 + servo.kd),
                0.0,
                0.0,
                servo.speed_limit,
            ],
            ctrlspec=int(mujoco.mjtCtrlInput.mjINPUT_POS),
        )
    else:
        back_emf = servo.back_emf_constant
        motor_resistance = back_emf * servo.voltage / servo.stall_torque  # the datasheet torque–speed line
        actuator.set_to_dcmotor(
            motorconst=[back_emf, back_emf],
            resistance=motor_resistance,
            saturation=[servo.torque_limit, 0.0, 0.0],
            controller=[
                firmware_voltage_gain(servo) * back_emf / motor_resistance,
                0.0,
                back_emf**2 / motor_resistance,
                0.0,
                0.0,
                servo.voltage,
            ],
            ctrlspec=int(mujoco.mjtCtrlInput.mjINPUT_POS),
        )
    return actuator


def velocity_loop_gain(servo: Servo, load_inertia: float) -> float:
    """G of the coppeliasim model, N·m·s/rad: the joint reaches its target speed in one CoppeliaSim step."""
    return (servo.armature + load_inertia) / COPPELIASIM_DYNAMICS_STEP


def firmware_voltage_gain(servo: Servo) -> float:
    """Kp_v of the MX-106 firmware, V/rad: K_P = P/8 PWM units per encoder tick."""
    per_tick = servo.firmware_p_gain / 8.0 / FIRMWARE_PWM_FULL_SCALE * servo.voltage
    return per_tick * TICKS_PER_TURN / (2.0 * math.pi)


def electrical_power(torque: np.ndarray, speed: np.ndarray, servo: Servo) -> np.ndarray:
    """Electrical power drawn by servos producing ``torque`` (N·m) at ``speed`` (rad/s), W; negative = regenerating."""
    current = torque / servo.torque_constant
    return current**2 * servo.resistance + servo.back_emf_constant * current * speed
