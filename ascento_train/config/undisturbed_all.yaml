# Every training episode undisturbed: no observation noise, no delay, no pushes (friction, mass
# and motor-strength randomization stay). A diagnostic, not a robot actor: the robot needs the
# robustness the disturbances train (v20 loses 16-17 points on 14-22 cm steps under them).
# Why: runs/a53's run-up troughs are mostly the clean condition's, and a quarter of clean
# episodes (undisturbed_quarter.yaml, runs/a54, 252 iterations) did not keep them away. With all
# episodes clean the clean condition is the training condition: if the clean reads still trough,
# the train/eval mismatch is not their cause (docs/training.md, "runs/a55").
randomization:
  undisturbed_episode_fraction: 1.0
