# Overlaid after stairs_anneal.yaml and stairs_anneal_std_hold.yaml: the anneal with the KL
# target back at train.yaml's 0.01 (the anneal halved it to 0.005); 48 steps per env and the
# 0.15 std floor stay. Trained with in runs/a18 (2026-12-20): it slid as well (docs/training.md).
# Why: runs/a17 (v10 resumed with the anneal and the 0.15 floor) slid as runs/a16 (0.12 floor)
# had: 14 cm from 70.3 % at 9700 to 41-59 % and 22 cm from 11.3 % to 1-6 % at 10300-10803 (300
# trials, stair mode on) while the learned std stayed at 0.15, so the floor is not the cause.
# Next suspects, one at a time: the halved KL target (this file), then the doubled steps.
ppo:
  desired_kl: 0.01
