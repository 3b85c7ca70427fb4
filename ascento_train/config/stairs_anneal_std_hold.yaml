# Overlaid after stairs_anneal.yaml: the same anneal with the sampling-std floor held at 0.15
# instead of 0.12. Trained with in runs/a17 (2026-12-20): it slid as well (docs/training.md).
# Why: runs/a16 (ascento_stairs_v10 resumed with stairs_anneal.yaml, docs/training.md) slid
# while the learned action std fell from 0.146 to the 0.12 floor (iterations 9700-10400): 14 cm
# from 62.0 to 49.0 %, 22 cm from 16.3 to 4.0 % (300 trials, stair mode on), and it stayed there
# once the std sat on the floor. runs/a15 also slid after 9500 (its std record was lost with
# the run). v10 itself, the mean of a15's 9400-9600, carries a learned std of ~0.15.
ppo:
  min_action_std: 0.15
