"""The paper's walk in MuJoCo, then a steady cycle of it: the metrics of each.

python examples/walk.py
"""

import hexgait
from hexgait.scenario import walk_settings
from hexgait.walk import simulate_walk

robot = hexgait.load_robot()
for warmup in (0, 1):
    walk = simulate_walk(robot, walk_settings({"warmup_cycles": warmup}))
    m = walk.metrics
    print(
        f"warm-up {warmup}: Σ RMS power {m.sum_rms_power_w:.3f} W, distance {m.distance_m * 1000:.1f} mm, "
        f"electrical cost of transport {m.electrical_cost_of_transport:.1f}, "
        f"{walk.statistics.wall_time_s:.1f} s of wall time"
    )
