# More samples per PPO update, nothing else: overlaid on ascento_stairs_v5's overlays
# (phase2_low_entropy, stairs_focus, stairs_explore, stairs_risk, stairs_precise) when resuming
# from its checkpoint. v5's batch is 512 envs x 24 steps = 12 288 samples (the paper: 4096 x 24).
# The earlier try at a larger batch (stairs_anneal.yaml: 48 steps per env) also halved the KL
# target and lowered the std floor, and its adaptive learning rate then sat at rsl_rl's floor
# (1e-5) for most iterations: that run did not measure the batch. This one doubles the envs
# (twice the terrain and spawn variety per update, not longer episodes of the same envs) and
# keeps v5's KL target (0.01) and std floor (0.22). On resume each env draws its curriculum
# level from the saved levels of its column.
ppo:
  num_envs: 1024
run:
  snapshot_every_iterations: 100
