# The paper's batch: 4096 envs x 24 steps = 98 304 samples per update, overlaid on v7's overlays
# (phase2_low_entropy, stairs_focus, stairs_explore, stairs_risk, stairs_precise, stairs_wide,
# stairs_wider, hold_then_go) when resuming from ascento_stairs_v8's checkpoint. Each doubling
# so far raised the step cells where longer runs at the smaller batch had not (512 -> 1024: v6,
# 1024 -> 2048: v7); continuing v8 at 2048 envs did not raise the stairs columns' training level
# (3.5-4.3 for 800 iterations, runs/v14). An iteration takes about twice as long again, so
# snapshots come every 25.
ppo:
  num_envs: 4096
run:
  snapshot_every_iterations: 25
