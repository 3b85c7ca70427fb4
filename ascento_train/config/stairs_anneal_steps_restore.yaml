# Overlaid after stairs_anneal.yaml and stairs_anneal_std_hold.yaml: the anneal with 24 steps per
# env per update, train.yaml's value (the anneal doubled it to 48); the halved KL target (0.005)
# and the 0.15 std floor stay. Trained with in runs/a19 (2026-12-20): it slid as well.
# Why: resumed from ascento_stairs_v10, the anneal slid with the 0.12 floor (runs/a16), with the
# 0.15 floor (runs/a17) and with the KL target back at 0.01 (runs/a18, stairs_anneal_kl_restore
# .yaml: 22 cm 8-11 % at 9700-10000, 300 trials, stair mode on, against v10's 22.0 %). The
# doubled batch is the anneal's last knob not yet undone (docs/training.md).
ppo:
  num_steps_per_env: 24
