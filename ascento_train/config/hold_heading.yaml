# Overlaid last on runs/a26's configuration (v12's twelve overlays + hold_then_go.yaml),
# resumed from runs/a26's last state.
# Why (2026-12-22): after a 2 s hold (`./run eval --hold-first-s 2`) ascento_stairs_v12 climbs
# 14 cm in 45 % of 300 trials against 70 % without a hold, and 900 iterations of hold-then-go
# episodes (runs/a26, hold_then_go.yaml) did not lift it (25-43 % at 300 trials). At the go it
# stands a median 0.34 rad (p90 0.83 rad) off the heading it was spawned with, facing the step
# (v11: 0.17 / 0.78): the hold does not hold the heading. heading_near_goal (0.1 per rad and
# second) does not hold it, and the hold-position episodes never asked for a heading other than
# the spawn's, so the yaw stick alone does nothing (`--turn-in-place`: 3-12 % turn).
# 1.0 per rad and second while told to hold: standing 0.3 rad off for a 2 s hold costs 0.6,
# a whole hold-position episode 0.8 rad off 4.8 (reward #1's best is 10); a turn in place
# at up to yaw_rate_free_rad_s (1 rad/s) costs no yaw-rate penalty.
rewards:
  hold_heading: 1.0
task:
  hold_heading_error_rad: [0.0, 0.8]
