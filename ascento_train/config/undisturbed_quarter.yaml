# A quarter of the training episodes undisturbed (2026-12-23; runs/a54, 252 iterations: the
# clean reads still troughed, docs/training.md "runs/a53").
# Why: runs/a53's run-up troughs are mostly the clean condition's: the same snapshots back off
# in 27-55 % of the protocol's step trials (no noise, no delay, no pushes) against 14-21 % under
# training's disturbances (`./run eval --disturbed`), and the clean means swing by 30 points
# where the disturbed ones move by a few. Every training step is disturbed, so the condition
# the protocol measures is one the actor never trained in. A quarter of clean episodes puts it
# in the training distribution and leaves three quarters for the robustness the robot needs.
randomization:
  undisturbed_episode_fraction: 0.25
