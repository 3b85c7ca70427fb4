# Overlaid last on the hold line (v13's fifteen overlays), resumed from ascento_stairs_v13's
# checkpoint (14400).
# Why (2026-12-22): the episode sum of hold_heading stayed flat at -0.47 to -0.70 through
# runs/a27-a29 (~1350 iterations), whether its coefficient was 1.0 or 4.0 (runs/a28), while the
# adaptive learning rate sat at 1e-5 to 5e-5: at the 0.12 action-std floor each update hits
# stairs_anneal.yaml's KL target of 0.005 after a tiny step. The KL target back at train.yaml's
# 0.01 (48 steps per env and the 0.12 floor stay). runs/a18 tried the same on the stairs line
# (with a 0.15 floor) and slid after its best snapshot; this run is read snapshot by snapshot.
ppo:
  desired_kl: 0.01
