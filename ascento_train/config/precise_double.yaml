# Overlaid last on runs/a21's configuration (v10's seven overlays + stairs_anneal.yaml +
# stair_mode_other_half.yaml), resumed from ascento_stairs_v10's checkpoint (9600).
# Why (2026-12-21, `./run eval --per-trial` on v10, 1000 other-terrains trials per mode): with
# stair mode on, 16.9 % of the trials end upright but outside 20 cm (stair mode off: 2.0 %).
# Their median distance left is 22 cm at 2 s and 27 cm at the end: most drive fast to the goal
# (0.85-0.95 m/s), pass within 7-19 cm of it at ~1.5 s, and park 20-30 cm past or beside it for
# the last 4 s (last second's path p50 0.10 m). stairs_precise.yaml's kernel exp(-(d / 0.25 m)^2)
# pulls hardest at 18 cm (2.9 per m of its best); parked at 25 cm a trial keeps 37 % of it.
# A tighter kernel would pull less at 25 cm (sigma 0.15: 1.4 per m), so the same kernel at twice
# the weight: the 25 cm -> 8 cm correction then pays ~12 of 30 instead of ~6 of 20.
rewards:
  position_precise: 20.0
