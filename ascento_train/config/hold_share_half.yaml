# Overlaid after hold_heading.yaml (and stairs_oblique.yaml) on the v13 line.
# Why (2026-12-22): hold_heading's episode sum stayed flat (-0.4 to -0.7) through runs/a27-a32,
# at learning rates 1e-5 to 1.7e-4 and at 512 x 48 and 4096 x 24 samples per update: the
# step size and the batch are not what it lacks. With a quarter of the episodes held, the hold
# is a small share of the samples; half of them held doubles it.
# Snapshots every 50 iterations: the first runs of it are short (one session's end).
task:
  hold_then_go_fraction: 0.5
run:
  snapshot_every_iterations: 50
