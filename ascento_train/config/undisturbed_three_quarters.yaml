# Three quarters of the training episodes undisturbed (2026-12-24; runs/a57, from v20).
# Why: with every episode undisturbed (undisturbed_all.yaml, runs/a55 -> v21) PPO from v20 learnt
# the high steps (26 cm 22 -> 50 %) but lost robustness under training's disturbances (other
# terrains 93.2 / 90.2 %). Half disturbed from v21 (undisturbed_half.yaml, runs/a56) lost the
# clean gains within 300 iterations. A quarter of the episodes with noise, delay and pushes, from
# v20 with a55's seed, tests whether the clean gains come with some robustness kept
# (docs/training.md, "runs/a57").
randomization:
  undisturbed_episode_fraction: 0.75
