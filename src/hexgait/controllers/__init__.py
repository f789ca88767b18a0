"""Controllers: what the legs are told, tick by tick, from what the robot senses.

The simulation and the hardware walker drive the same :class:`~hexgait.controllers.base.Controller` protocol: each
control tick they hand it an :class:`~hexgait.controllers.base.Observation` and send the joint targets of the
:class:`~hexgait.controllers.base.Command` it returns. An open-loop controller
(:class:`~hexgait.controllers.base.OpenLoopController`) also plans every tick up front, so that unreachable targets
are refused before anything moves and the simulation can run whole cycles in one native call. A new controller is
one module and one line in :mod:`hexgait.controllers.registry`.
"""
