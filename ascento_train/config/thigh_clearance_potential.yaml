# The thighs' clearance as potential-based shaping, on stairs tiles (2026-12-25). Overlaid last
# on v25's configuration.
# Why: thigh_clearance.yaml (per second of shortfall) made a touch the cheaper way out: a robot
# that hovers with a knee near a riser's edge pays every second until the episode ends, and a
# thigh contact ends it at once for the termination's 2. In runs/a66 the stairs episodes ended
# by a thigh rose from ~30 % (runs/a64, a65) to 40-43 % within 250 iterations, and v25's 14 cm
# read fell from 86.7 to 80.7 % (thigh falls 11.0 -> 14.3 %; 300 trials). Paid as the change of
# the shortfall instead, an episode's undiscounted sum is its last shortfall minus its first:
# each approach to an edge costs and each retreat refunds, and a touch (shortfall 1 for that
# thigh) costs the coefficient once, on top of the termination. Under PPO's discount (gamma
# 0.99 per 20 ms step) a held shortfall s still costs 0.01 x 8 x s per step, 4 s per second:
# the per-second price of thigh_clearance.yaml, now with a touch that costs more than hovering.
rewards:
  thigh_clearance: -8.0
  thigh_clearance_margin_m: 0.05
  thigh_clearance_stairs_only: true
  thigh_clearance_potential: true
