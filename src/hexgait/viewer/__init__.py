"""The browser viewer of a walk (``hexgait view``, ``hexgait walk --serve``), on viser: the robot and its ground
in 3-D, a timeline with play/pause, speed and scrubbing, the foot contacts and ground-force arrows, the centre of
mass and the support polygon, and the joint torque and power traces with a cursor at the time shown.

:mod:`~hexgait.viewer.frames` computes what is drawn at each instant with hexgait's kinematics (no MuJoCo);
:mod:`~hexgait.viewer.ground` meshes the terrain; :mod:`~hexgait.viewer.scene` holds the 3-D nodes;
:mod:`~hexgait.viewer.traces` the charts' series; :mod:`~hexgait.viewer.server` serves it all;
:mod:`~hexgait.viewer.page` writes it as one self-contained HTML file; :mod:`~hexgait.viewer.live` feeds a walk
to the server while it is simulated. viser is imported only when a page is served or written
(``pip install 'hexgait[viewer]'``).
"""
