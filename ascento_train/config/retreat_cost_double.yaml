# Twice the run-up's price (2026-12-24). Overlaid last (after undisturbed_half.yaml and
# fine_tune_kl_half.yaml) on v22's configuration, resumed from ascento_stairs_v22's checkpoint.
# Why: runs/a57, a58 and a59 all swing 15-25 points in their clean 300-trial reads between
# snapshots 100 iterations apart, whatever the undisturbed share (0.5, 0.75) or KL target
# (0.01, 0.005). The swing is the share of step trials that back off more than 30 cm before
# the riser: 10-15 % in the good snapshots, 28-40 % in the troughs (docs/training.md,
# "runs/a58", "runs/a59"). retreat_cost.yaml's 2 per metre did not stop that mode; 4 per metre
# makes a 0.5 m run-up cost a fifth of a success's reward #1. runs/a60 changes only this
# against runs/a58 (v22 + half undisturbed + half the KL target), whose disturbed reads
# came back level with v20's.
rewards:
  retreat: -4.0
