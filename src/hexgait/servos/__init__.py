"""Servo laws: how a joint's servo turns its position target into torque, one class per law (`--servo`).

A law is mathematics, not MuJoCo: from the servo's datasheet, its gains (the robot file's
``[servo_laws.NAME]`` table) and the inertia it moves, it gives the parameters of a DC motor with an on-board
controller (:class:`~hexgait.servos.base.DcMotor`), which the physics builds as a native MuJoCo ``dcmotor``
actuator. A new law is one module and one line in :mod:`hexgait.servos.registry`.
"""
