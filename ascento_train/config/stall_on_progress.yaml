# Reward #3 (stall) on progress toward the goal, on stairs tiles (2026-12-24). Overlaid last on
# runs/a60's configuration (v23's).
# Why: the dips of a60's step reads that are not run-ups are trials that come to the riser and
# drive to and fro before it without lifting until the 6 s run out (snapshot 19400 at 22 cm:
# 21.3 % of the trials, 19600 7.2 %, v23 12.5 %, v20 4.2 %; 600 trials each). They still drive
# 0.20-0.23 m in their last second, above #3's 0.1 m/s, so by the paper's |v| they never stall.
# Measured on the speed toward the goal they do: to and fro earns nothing but the time lost, and
# each such second now costs what a parked one costs (1). Backing off for a run-up pays it too,
# on top of the retreat price. The other terrains keep the paper's |v|.
rewards:
  stall_on_progress: true
