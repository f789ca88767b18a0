"""The MuJoCo model of a robot on a terrain, generated from the robot description with ``mujoco.MjSpec``.

Bodies follow the project's joint convention: each leg is a chain coxa → femur → tibia → tarsus of hinge joints,
the coxa turning about the leg frame's z axis and the others about its y axis (positive pitches the link down).
Masses are where :class:`hexgait.kinematics.MassModel` puts them: the body box, each link's structure as a capsule
along the link, each servo's housing as a box centred on its joint axis (on the link that carries it), so the
physics and the kinematics agree on the centre of mass. Each foot is a ball whose bottom is the foot tip of the
kinematics. Every robot geom collides with the ground and with the other robot geoms, except across a joint
(MuJoCo's parent–child filter): legs can hit the body and each other.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from hexgait.description import JOINT_NAMES, JOINTS, LEG_NAMES, Leg, RobotDescription, Servo, joint_name
from hexgait.errors import HexgaitError
from hexgait.servos.base import DcMotor, ServoLaw
from hexgait.servos.registry import servo_law
from hexgait.terrain import Terrain
from hexgait.terrain.base import PLANE_HALF_SIZE

TORSO = "torso"
IMU = "imu"  # the site of the body's gyro and accelerometer, at the body frame origin
IMPRATIO = 100.0  # frictional over normal constraint impedance: sticking friction without the noslip pass
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_GROUND_BITS, _ROBOT_BITS = 1, 2
_TOUCH_SITE_SCALE = 1.2  # the touch zone is a little larger than the foot ball
_HFIELD_BASE = 0.05  # m of solid below the lowest heightfield point
_BOX_BASE = 0.05  # m of solid below the floor under a terrain's box
GROUND = "world"  # the body whose geoms are the ground: the world's own are the terrain's and nothing else

# MuJoCo prints its warnings on standard error and appends them to MUJOCO_LOG.TXT in the working folder. hexgait
# reads the data's warning counters itself and raises on those that spoil a walk (a DivergenceError, one line), so
# MuJoCo's own words go to this module's logger, silent unless the application configures logging.
mujoco.set_mju_user_warning(logging.getLogger(__name__).warning)


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled model and where its parts live in MuJoCo's arrays.

    Attributes:
        model: the compiled model.
        spec: the spec it was compiled from (for export).
        robot, terrain, servo, friction, timestep: what it was built from (``servo``: the servo law's name).
        qpos_index: addresses of the 24 joints in qpos, shape (24,).
        sensors: name → slice of ``sensordata`` for every sensor.
    """

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    robot: RobotDescription
    terrain: Terrain
    servo: str
    friction: float
    timestep: float
    qpos_index: np.ndarray
    sensors: dict[str, slice] = field(default_factory=dict)

    def sensor(self, sensordata: np.ndarray, name: str) -> np.ndarray:
        """The columns of one sensor in ``sensordata`` of shape (..., nsensordata)."""
        return sensordata[..., self.sensors[name]]

    def export(self, path: Path, keyframe: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Write the scene as MJCF that plain ``mujoco`` loads, with an optional ``stand`` keyframe (qpos, ctrl)."""
        spec = mujoco.MjSpec.from_string(self.spec.to_xml())  # an independent copy, as plain MuJoCo will read it
        if keyframe is not None:
            spec.add_key(name="stand", qpos=keyframe[0].tolist(), ctrl=keyframe[1].tolist())
            spec.compile()
        path.write_text(spec.to_xml(), encoding="utf-8")


def build_scene(
    robot: RobotDescription,
    terrain: Terrain,
    servo: str = "coppeliasim",
    friction: float = 1.0,
    timestep: float = 0.002,
) -> Scene:
    """Compile the robot on the terrain.

    Args:
        robot: the description every number comes from.
        terrain: the ground.
        servo: the servo law's name (:mod:`hexgait.servos.registry`).
        friction: Coulomb friction coefficient μ between the robot and the ground.
        timestep: physics step, s.
    """
    if not (math.isfinite(friction) and 0.0 < friction <= 10.0):
        raise HexgaitError(f"friction {friction}: must be in (0, 10]")
    if not (math.isfinite(timestep) and 1e-5 <= timestep <= 0.01):
        raise HexgaitError(f"timestep {timestep} s: must be between 1e-5 and 0.01 s")
    spec = mujoco.MjSpec()
    spec.modelname = f"hexgait_{robot.name}"
    spec.compiler.degree = False  # every angle here is in radians
    spec.option.timestep = timestep
    law = servo_law(servo, robot)
    spec.option.integrator = _INTEGRATORS[law.integrator]
    # MuJoCo's soft friction lets a loaded foot creep (35 mm in 6 s standing on a 20° slope at μ = 1 by default).
    # Elliptic cones with a high impedance ratio hold it to 0.4 mm in 6 s and, unlike the noslip pass, converge as
    # the step shrinks (the convergence study in docs/physics.md).
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    _add_visuals(spec)
    for ground in add_ground(spec, terrain):
        ground.friction = [friction, 0.005, 0.0001]
        ground.contype, ground.conaffinity = _GROUND_BITS, _ROBOT_BITS
        ground.material = "ground" if ground.name == "ground" else "box"
        ground.priority = 1  # its friction, not the mix of both geoms (MuJoCo takes the max), governs contacts
    torso = _add_robot(spec, robot, law)
    _add_sensors(spec, torso)
    try:
        model = spec.compile()
    except ValueError as exc:  # a description MuJoCo cannot build is the description's fault
        raise HexgaitError(f"robot {robot.name!r} does not compile into a MuJoCo model: {exc}") from None
    qpos_index = np.array([model.jnt_qposadr[model.joint(j).id] for j in JOINTS])
    sensors = {
        model.sensor(i).name: slice(model.sensor_adr[i], model.sensor_adr[i] + model.sensor_dim[i])
        for i in range(model.nsensor)
    }
    return Scene(model, spec, robot, terrain, servo, friction, timestep, qpos_index, sensors)


def add_ground(spec: mujoco.MjSpec, terrain: Terrain) -> list[mujoco.MjsGeom]:
    """The terrain's geoms, all the world body's own (contact sensors find the ground by it): ``ground``, a plane
    (pitched by its slope about the world y axis) or a heightfield, then its boxes, ``ground_box_K``."""
    if terrain.heights is None:
        half = terrain.slope / 2.0
        plane = spec.worldbody.add_geom(
            name="ground",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[PLANE_HALF_SIZE, PLANE_HALF_SIZE, 0.1],
            quat=[math.cos(-half), 0.0, math.sin(-half), 0.0],
        )
        return [plane, *_add_boxes(spec, terrain.boxes)]
    low, high = float(terrain.heights.min()), float(terrain.heights.max())
    half_x, half_y = terrain.half_extent
    spec.add_hfield(
        name="terrain",
        size=[half_x, half_y, max(high - low, 1e-6), _HFIELD_BASE],
        nrow=terrain.heights.shape[0],
        ncol=terrain.heights.shape[1],
        userdata=terrain.heights.ravel().tolist(),
    )
    return [
        spec.worldbody.add_geom(
            name="ground", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", pos=[0.0, 0.0, low]
        )
    ]


def _add_boxes(spec: mujoco.MjSpec, boxes: np.ndarray | None) -> list[mujoco.MjsGeom]:
    """Box geoms of the boxes (n, 2, 3) on the floor, each reaching ``_BOX_BASE`` below it: a block of height 0
    is still a box."""
    if boxes is None:
        return []
    lower, upper = boxes[:, 0].copy(), boxes[:, 1]
    lower[:, 2] -= _BOX_BASE
    return [
        spec.worldbody.add_geom(
            name=f"ground_box_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=((high - low) / 2).tolist(),
            pos=((high + low) / 2).tolist(),
        )
        for k, (low, high) in enumerate(zip(lower, upper, strict=True))
    ]


def _add_visuals(spec: mujoco.MjSpec) -> None:
    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=300,
        height=300,
        rgb1=[0.78, 0.80, 0.82],
        rgb2=[0.62, 0.65, 0.68],
    )
    spec.add_material(name="ground", textures=["", "grid"], texrepeat=[40, 40])  # slot 1: the RGB texture
    spec.add_material(name="box", rgba=[0.55, 0.58, 0.62, 1.0])  # a terrain's boxes, plain: their edges show
    # A spot light that follows the robot: crisp shadows without the artefacts of a directional light's huge map.
    spec.worldbody.add_light(
        pos=[0, 0, 2.0],
        dir=[0, 0, -1],
        type=mujoco.mjtLightType.mjLIGHT_SPOT,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        targetbody=TORSO,
        cutoff=45.0,
        castshadow=1,
    )
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720


def _add_robot(spec: mujoco.MjSpec, robot: RobotDescription, law: ServoLaw) -> mujoco.MjsBody:
    body, servo = robot.body, robot.servo
    torso = spec.worldbody.add_body(name=TORSO)
    torso.add_freejoint(name="root")
    torso.add_site(name=IMU, pos=[0.0, 0.0, 0.0], size=[0.005, 0, 0])
    _robot_geom(
        torso,
        name="body",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[body.length / 2, body.width / 2, body.height / 2],
        pos=[0.0, 0.0, body.height / 2],
        mass=body.mass,
        rgba=[0.25, 0.27, 0.32, 1],
    )
    for leg in robot.legs:
        mount = leg.mount
        yaw = [math.cos(mount.yaw / 2), 0.0, 0.0, math.sin(mount.yaw / 2)]
        # The coxa servo sits on the body, its output axis vertical at the mount.
        _housing(torso, f"{leg.name}_coxa_servo", servo, [mount.x, mount.y, mount.z], yaw, vertical_axis=True)
        parent, origin, rotation = torso, [mount.x, mount.y, mount.z], yaw
        for k, joint in enumerate(JOINT_NAMES):
            link = parent.add_body(name=f"{leg.name}_{joint}", pos=origin, quat=rotation)
            link.add_joint(
                name=joint_name(leg.name, joint),
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0.0, 0.0, 1.0] if k == 0 else [0.0, 1.0, 0.0],
                range=list(leg.joint_limits[k]),
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=servo.armature,
                frictionloss=servo.friction,
            )
            length = leg.lengths[k]
            tube_end = length - leg.foot_radius if joint == "tarsus" else length
            tube = _robot_geom(
                link,
                name=f"{leg.name}_{joint}_link",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                size=[leg.link_radius, 0, 0],
                fromto=[0, 0, 0, tube_end, 0, 0],
                mass=leg.link_mass[k] if joint != "tarsus" else 0.0,
                rgba=[0.75, 0.77, 0.80, 1],
            )
            if joint == "tarsus":
                # The tube stops at the foot ball; the link's structure mass sits where the mass model puts it, at
                # the middle of the whole link, so that physics and kinematics agree on the centre of mass.
                tube.density = 0.0
                _structure_mass(link, f"{leg.name}_{joint}_mass", leg.link_radius, length, leg.link_mass[k])
                _add_foot(link, leg.name, leg.foot_radius, tube_end)
            else:  # the next joint's servo rides at this link's end
                _housing(link, f"{leg.name}_{JOINT_NAMES[k + 1]}_servo", servo, [length, 0, 0], [1, 0, 0, 0])
            name = joint_name(leg.name, joint)
            add_actuator(spec, name, law.motor(_distal_inertia(leg, servo, k)))
            parent, origin, rotation = link, [length, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    return torso


def add_actuator(spec: mujoco.MjSpec, joint: str, motor: DcMotor) -> None:
    """A position-commanded ``dcmotor`` actuator of the joint's name, from the servo law's motor."""
    actuator = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    actuator.set_to_dcmotor(
        motorconst=[motor.torque_constant, motor.back_emf_constant],
        resistance=motor.resistance,
        saturation=[motor.torque_limit, 0.0, 0.0],
        controller=[motor.kp, motor.ki, motor.kd, 0.0, 0.0, motor.input_limit],
        ctrlspec=int(mujoco.mjtCtrlInput.mjINPUT_POS),
    )


def _distal_inertia(leg: Leg, servo: Servo, joint: int) -> float:
    """Inertia, about joint ``joint``'s axis, of everything it moves with the leg held straight (point masses, as
    in the mass model), rotor excluded; kg·m²."""
    axes = np.concatenate([[0.0], np.cumsum(leg.lengths)]) - np.concatenate([[0.0], np.cumsum(leg.lengths)])[joint]
    links = sum(m * ((axes[k] + axes[k + 1]) / 2) ** 2 for k, m in enumerate(leg.link_mass) if k >= joint)
    servos = servo.mass * np.sum(axes[joint + 1 : 4] ** 2)  # the servos riding on the moved links
    return float(links + servos)


def _structure_mass(body: mujoco.MjsBody, name: str, radius: float, length: float, mass: float) -> None:
    """A link's structure mass as a capsule from its joint to its end that collides with nothing and is not drawn
    (group 3)."""
    geom = body.add_geom(
        name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, 0, 0], fromto=[0, 0, 0, length, 0, 0], group=3
    )
    geom.mass = mass
    geom.contype, geom.conaffinity = 0, 0


def _add_foot(tarsus: mujoco.MjsBody, leg: str, radius: float, centre: float) -> None:
    foot = _robot_geom(
        tarsus,
        name=f"{leg}_foot",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, 0, 0],
        pos=[centre, 0, 0],
        mass=0.0,
        rgba=[0.1, 0.1, 0.1, 1],
    )
    foot.density = 0.0
    tarsus.add_site(name=f"{leg}_foot", pos=[centre, 0, 0], size=[radius * _TOUCH_SITE_SCALE, 0, 0])
    tarsus.add_site(name=f"{leg}_tip", pos=[centre + radius, 0, 0], size=[0.002, 0, 0])


def _housing(
    body: mujoco.MjsBody, name: str, servo: Servo, pos: list[float], quat: list[float], vertical_axis: bool = False
) -> None:
    """A servo housing: a box centred on its joint axis, depth along the axis, height along the link."""
    width, height, depth = servo.size
    half = [height / 2, depth / 2, width / 2] if not vertical_axis else [height / 2, width / 2, depth / 2]
    _robot_geom(
        body,
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        pos=pos,
        quat=quat,
        mass=servo.mass,
        rgba=[0.12, 0.12, 0.14, 1],
    )


def _robot_geom(body: mujoco.MjsBody, mass: float, **attributes: object) -> mujoco.MjsGeom:
    geom = body.add_geom(**attributes)
    if mass > 0:
        geom.mass = mass
    geom.contype, geom.conaffinity = _ROBOT_BITS, _GROUND_BITS | _ROBOT_BITS
    return geom


def _add_sensors(spec: mujoco.MjSpec, torso: mujoco.MjsBody) -> None:
    sensor = mujoco.mjtSensor
    obj = mujoco.mjtObj
    for joint in JOINTS:
        spec.add_sensor(name=f"tau_{joint}", type=sensor.mjSENS_ACTUATORFRC, objtype=obj.mjOBJ_ACTUATOR, objname=joint)
    for joint in JOINTS:
        spec.add_sensor(name=f"omega_{joint}", type=sensor.mjSENS_JOINTVEL, objtype=obj.mjOBJ_JOINT, objname=joint)
    for joint in JOINTS:
        spec.add_sensor(name=f"q_{joint}", type=sensor.mjSENS_JOINTPOS, objtype=obj.mjOBJ_JOINT, objname=joint)
    spec.add_sensor(name="torso_pos", type=sensor.mjSENS_FRAMEPOS, objtype=obj.mjOBJ_XBODY, objname=TORSO)
    spec.add_sensor(name="torso_quat", type=sensor.mjSENS_FRAMEQUAT, objtype=obj.mjOBJ_XBODY, objname=TORSO)
    spec.add_sensor(name="gyro", type=sensor.mjSENS_GYRO, objtype=obj.mjOBJ_SITE, objname=IMU)
    spec.add_sensor(name="com", type=sensor.mjSENS_SUBTREECOM, objtype=obj.mjOBJ_BODY, objname=TORSO)
    for leg in LEG_NAMES:
        spec.add_sensor(name=f"touch_{leg}", type=sensor.mjSENS_TOUCH, objtype=obj.mjOBJ_SITE, objname=f"{leg}_foot")
    for leg in LEG_NAMES:
        spec.add_sensor(name=f"tip_{leg}", type=sensor.mjSENS_FRAMEPOS, objtype=obj.mjOBJ_SITE, objname=f"{leg}_tip")
    for leg in LEG_NAMES:  # the foot ball's centre velocity and spin: together they give the slip at the contact
        spec.add_sensor(
            name=f"footvel_{leg}", type=sensor.mjSENS_FRAMELINVEL, objtype=obj.mjOBJ_SITE, objname=f"{leg}_foot"
        )
        spec.add_sensor(
            name=f"footspin_{leg}", type=sensor.mjSENS_FRAMEANGVEL, objtype=obj.mjOBJ_SITE, objname=f"{leg}_foot"
        )
    for leg in LEG_NAMES:  # the foot's contact force in the contact frame: normal, then two tangential
        _contact_sensor(spec, f"grf_{leg}", (obj.mjOBJ_GEOM, f"{leg}_foot"), (obj.mjOBJ_BODY, GROUND), _FORCE)
    _contact_sensor(spec, "self_contacts", (obj.mjOBJ_XBODY, TORSO), (obj.mjOBJ_XBODY, TORSO), _FOUND)
    _contact_sensor(spec, "body_ground_contacts", (obj.mjOBJ_BODY, TORSO), (obj.mjOBJ_BODY, GROUND), _FOUND)


_FOUND, _FORCE = 1, 2  # contact sensor data: the number of matching contacts; the force of the first


def _contact_sensor(
    spec: mujoco.MjSpec, name: str, first: tuple[mujoco.mjtObj, str], second: tuple[mujoco.mjtObj, str], data: int
) -> None:
    """A contact sensor matching contacts between two objects (a subtree with itself: self-collisions)."""
    spec.add_sensor(
        name=name,
        type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=first[0],
        objname=first[1],
        reftype=second[0],
        refname=second[1],
        intprm=[data, 0, 1],  # data field(s), unsorted reduction, one slot
    )
