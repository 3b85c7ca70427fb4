# Beyond the paper: the critic also sees the time left in the episode (units of T). The task is
# finite-horizon (no bootstrap on time-outs, reward #1 only in the last T_r = 2 s of T = 6 s),
# so a state's value depends on the time left, and a critic without it averages over it: at
# the goal with 4 s left and with 1 s left it must predict one value. Resuming a checkpoint
# trained without it widens its critic by one zero-weighted input (train.py), so the value is
# unchanged at the start. The actor and its exported contract do not change.
critic_inputs:
  time_left: true
