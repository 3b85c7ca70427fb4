# Twice stairs_wide.yaml's batch again, nothing else: overlaid on ascento_stairs_v6's overlays
# (phase2_low_entropy, stairs_focus, stairs_explore, stairs_risk, stairs_precise, stairs_wide)
# when resuming from runs/v11 (v6's run). 2048 envs x 24 steps = 49 152 samples per update (the
# paper: 4096 x 24). v11 showed that doubling the envs at v5's KL target (0.01) and std floor
# (0.22) raised the step cells where longer runs at the smaller batch had not; this measures the
# next doubling. An iteration takes about twice as long, so snapshots come every 50.
ppo:
  num_envs: 2048
run:
  snapshot_every_iterations: 50
