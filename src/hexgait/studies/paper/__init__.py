"""The paper's four studies (Sec. 4.2–4.5), one module each, with its axes and its other parameters: wave gait,
10 mm/s, 6 s cycle, μ = 1, one full gait cycle measured from the standing stance (no warm-up)."""

STEP_HEIGHTS = [0.025, 0.05, 0.075, 0.1]  # m, the paper's four curves
