# Two training runs side by side on a 2-core machine (2026-12-24): one core each.
# Why: with the defaults (2 physics threads, 2 torch threads in the PPO update) two runs
# oversubscribe the cores, and torch's busy-waiting threads stretched each update from 1.2 s
# to 20-23 s (runs/a61 and a62 for their first iterations). The training itself is unchanged.
sim:
  physics_threads: 1
run:
  torch_threads: 1
  learn_torch_threads: 1
