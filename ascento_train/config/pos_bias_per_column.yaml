# Reward #2 (pos_bias) with one switch per curriculum column instead of the paper's one for
# all: each column keeps #2 until the running mean of #1 over its own episodes reaches half of
# #1's best. Why: under the single switch, the flat tiles pay half of #1 early (a fresh start
# turned #2 off at iteration 64), long before a stairs tile has paid anything, so the stairs
# columns never got #2's push toward the goal. Resuming a single-switch checkpoint with this
# overlay starts every column's switch afresh, on. Not yet trained with (2026-12-18). Limit: a
# robot waiting 0.6 m before a riser earns 7.4 of #1's 10, so a stairs column near 45 % success
# switches off soon as well; it helps a column that earns little (docs/training.md).
rewards:
  pos_bias_per_column: true
