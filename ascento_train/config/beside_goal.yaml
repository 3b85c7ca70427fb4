# Overlaid last on ascento_brake_wip's configuration (runs/a23: ... + precise_double.yaml +
# approach_brake.yaml), resumed from its checkpoint (11300).
# Why (2026-12-21, `./run eval --per-trial`, 2000 trials of 11300): with stair mode on 7.2 % of
# the other-terrains trials end upright outside 20 cm. They no longer park after an overshoot
# (approach_brake.yaml) but hover at the radius: median 21, 19, 20, 20 cm left at 2-5 s, 0.18 m
# driven in the last second, and the goal beside them at the end (bearing p50 1.19 rad). A
# wheeled biped reaches a point beside it only by turning first, and between 0.5 m and the goal
# nothing in #1-#4 asks for it (#4 faces the goal only beyond 0.5 m). 0.5 per second beside the
# goal: hovering beside it for the 4 s costs 2, a tenth of what position_precise pays.
rewards:
  beside_goal: 0.5
  beside_goal_inner_m: 0.1
