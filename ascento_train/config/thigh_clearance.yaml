# The thighs' clearance above the terrain as a shaping term, on stairs tiles (2026-12-25).
# Overlaid last on v25's configuration.
# Why: v25 climbs 14 cm less often than v23 (84.3 against 88.1 %, 2000 trials), and a thigh
# touching the riser ends 11.0 % of its 14 cm trials against v23's 4.7 % (300 trials, seed
# 12345). A touch ends the episode, so until then the thigh's approach to the step earns
# nothing either way; this term prices it before the touch. Measured on the same trials (the
# lowest point of either thigh capsule over the height map): v25's thigh falls come from
# clearances of 0-0.3 cm, its 14 cm successes keep a median of 5.8 cm (5th percentile 1.9 cm),
# its 22 and 26 cm successes 3.1 and 1.3 cm: a high step is climbed with the knee close to its
# edge, so the price is small: at -4 per second a 26 cm success of v25 pays ~0.7 per thigh,
# against the 30 that #1 and position_precise pay at best.
rewards:
  thigh_clearance: -4.0
  thigh_clearance_margin_m: 0.05
  thigh_clearance_stairs_only: true
