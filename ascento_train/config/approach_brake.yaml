# Overlaid last on ascento_precise_wip's configuration (runs/a22: v10's seven overlays +
# stairs_anneal.yaml + stair_mode_other_half.yaml + precise_double.yaml), resumed from its
# checkpoint (10700).
# Why (2026-12-21): runs/a22 lifted the other terrains with stair mode on from 80.2 % (v10) to
# 86.6 % (2000 trials) and then stalled (300-trial checks at 10800 and 10900 level with 10700).
# v10's misses there arrive at 0.85-0.95 m/s, pass 7-19 cm from the goal at ~1.5 s and park
# 20-30 cm past it; reward #1's window pays for coming back only after t = 4 s. A braking
# profile v <= 2 d (1/s) is paid for at once: passing the goal at 0.9 m/s and 10 cm costs
# 2 * 0.49 = ~1 per second, as much as the stall term. It allows 0.6-1.6 m/s at the riser of a
# step (the goal lies 0.3-0.8 m beyond the top edge), so a climb's run-up is hardly touched.
rewards:
  approach_speed: -2.0
  approach_speed_per_s: 2.0
