# Overlaid on the hold line (after hold_heading.yaml); resumed from runs/a28's last state.
# Why (2026-12-22): the paper spawns every stairs episode facing the step within +-0.1 rad, so
# the actors never learned to line up first. After a 2 s hold ascento_stairs_v12 faces a median
# 0.31 rad (p90 0.81) away, and its 14 cm success by that heading is 74 / 69 / 47 / 8 % for
# < 0.1 / 0.1-0.25 / 0.25-0.5 / > 0.5 rad (`./run eval --hold-first-s 2`, 300 trials). Neither
# hold_then_go.yaml nor hold_heading.yaml (1.0, then 4.0) taught it to hold its heading in
# ~650 iterations (the adaptive learning rate sits on its 1e-5 floor). A robot an operator
# lines up by eye will not face a step within 0.1 rad either: half the stairs episodes now start
# 0.1-0.6 rad off, either side, with the goal still straight up the step.
task:
  stairs_spawn_yaw_wide_fraction: 0.5
  stairs_spawn_yaw_wide_rad: [0.1, 0.6]
