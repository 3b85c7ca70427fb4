# Half the training episodes undisturbed (2026-12-24; runs/a56, from v21).
# Why: with every episode undisturbed (undisturbed_all.yaml, runs/a55) the clean run-up troughs
# went away and 26 cm rose from 25 to ~50 %, but under training's disturbances the actor (v21)
# lost 9-12 points at 14-18 cm and fell below 95 % on the other terrains. Half the episodes
# disturbed is meant to buy the robustness back while the clean half keeps the protocol's
# condition in training (docs/training.md, "runs/a55").
randomization:
  undisturbed_episode_fraction: 0.5
