# Last phase of the stairs training: less sampling noise, overlaid after stairs_explore.yaml.
# From iteration 12910 (ascento_stairs_v5's run, continued): every learned action std had gone
# below stairs_explore's floor of 0.22 (learned 0.11 / 0.15 / 0.003 / 0.03 / 0.19 / 0.15 for
# left hip, knee, right hip, knee, left, right wheel), so all six were sampled with 0.22 and the
# stairs columns' level had been flat at 3.3-3.5 for 1200 iterations. The deployed actor runs
# deterministic: a lower floor lets the policy train on the precision it will run with, while
# still keeping every std off the collapse that stalled learning at iteration 2877 (0.004).
ppo:
  min_action_std: 0.12
  # From iteration ~13700: snapshots 300 iterations apart still differed by 10-20 points at
  # 14 cm (500-trial checks: 67.4, 58.0, 48.8, 53.2 %), a sign of noisy updates: the batch is
  # 512 envs x 24 steps (the paper: 4096 x 24) while each update still moves the policy by the
  # full KL target. Twice the batch per update and half the KL target.
  num_steps_per_env: 48
  desired_kl: 0.005
run:
  snapshot_every_iterations: 100
