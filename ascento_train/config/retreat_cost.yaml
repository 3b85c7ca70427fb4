# A run-up's price (2026-12-23). Overlaid last on v18's configuration.
# Why: the troughs of v18's fine-tunes (runs/a45's 17100 and 17200) are a change of strategy:
# 77-90 % of their step trials back off more than 30 cm before the riser and take a run-up,
# at every height alike (the actor is blind, so it decides at its spawn), and 18-22 % never
# reach the riser in the 6 s. Those trials climb far less (17200: 48 / 46 / 26 % at
# 14 / 18 / 22 cm). Reward #2 priced driving away from the goal, but it is off for good once
# #1 reaches half its best, and since then a run-up costs only time, which reward #1's window
# (the last 2 s) does not see until it is too late.
# 2 per metre driven away, on stairs tiles, farther than near_goal_m from the goal: a 0.5 m
# run-up costs 1, a tenth of a success's reward #1, so it still pays where it lifts the
# success rate by more than that.
rewards:
  retreat: -2.0
  retreat_stairs_only: true
