# The yaw-rate cost on the part of |yaw rate| beyond 1 rad/s only. Why: the fresh start under
# train.yaml's -0.05 w^2 on every yaw rate (models/checkpoints/ascento_scratch_wip, 1969
# iterations) never learned to turn: on other terrains its median bearing error to the goal
# stayed at 1.8 rad for the whole 6 s and it stopped 0.3-0.5 m beside the goal (a probe of
# 200 trials, docs/training.md). A 90 deg turn at 1 rad/s is now free; a spin still costs:
# mean 2 rad/s over a 6 s episode -1.2, 3 rad/s -4.8, 14 rad/s (v9) -203, against reward #1's
# best episode sum of 10.
rewards:
  yaw_rate: -0.2
  yaw_rate_free_rad_s: 1.0
