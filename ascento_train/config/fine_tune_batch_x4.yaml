# Overlaid last on v17's configuration (v16's nineteen overlays + stair_mode_other_three_quarters),
# resumed from ascento_stairs_v17's checkpoint (16450).
# Why (2026-12-23): runs/a39, a40 and a41 all read best 50-100 iterations after their resume and
# then slid on the steps while the training curves stayed flat, and a41's half KL target did not
# measurably slow the slide. Each update here is 512 envs x 48 steps = 24 576 samples (the paper:
# 4096 x 24 = 98 304). In the v2-v9 line every doubling of the batch raised the step cells where
# longer runs at the smaller batch had not (512 -> 1024: v6, 1024 -> 2048: v7, 2048 -> 4096: v9).
# On the hold line, runs/a32 (v13 at 4096 x 24, KL target 0.005) read level with v13 after 200
# iterations; this run keeps v17's KL target of 0.01, so the adaptive learning rate can rise with
# the cleaner gradient. Four times the samples per update, keeping the 48-step rollouts:
# 2048 envs x 48 steps = 98 304.
# An iteration takes longer (runs/a42: median 17.2 s against a40's 5.1 s), so snapshots come every 25.
ppo:
  num_envs: 2048
run:
  snapshot_every_iterations: 25
