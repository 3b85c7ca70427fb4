# Overlaid after hold_heading.yaml, resumed from models/checkpoints/ascento_hold_wip (runs/a28,
# 125 iterations: no movement, docs/training.md).
# Why (2026-12-22): under hold_heading 1.0 the episode sum of hold_heading stayed at -0.57 to
# -0.70 over runs/a27's 406 iterations, and the heading at the go after a 2 s hold was still
# p50 0.43 rad at iteration 13500: against reward #1's spread (0 to 10 per episode) a cost of
# ~0.6 barely moves PPO's normalized advantages. 4.0 per rad and second: a hold-position
# episode left 0.4 rad off costs 9.6, as much as reward #1's best; a 2 s hold 0.34 rad off 2.7.
rewards:
  hold_heading: 4.0
