# Overlaid last on v17's configuration (v16's nineteen overlays + stair_mode_other_three_quarters),
# resumed from ascento_stairs_v17's checkpoint (16450).
# Why (2026-12-23): runs/a39 and runs/a40 both read best 50-100 iterations after their resume and
# then slid on the steps (a40: 14 cm 82 -> 69-79 % in 300-trial reads by 16950) while the
# training curves stayed flat. hold_kl_restore.yaml put the KL target back at 0.01 for the hold
# line; at the resumed line's level each update may move the policy more than its gains carry.
# Half the KL target again (stairs_anneal.yaml's 0.005), to test whether the slide slows.
ppo:
  desired_kl: 0.005
