# The order an operator commands the robot in: hold position, switch stair mode on, send it up.
# The paper's episodes start with their goal and stair mode set; measured with `./run eval
# --hold-first-s 2` (500 trials, stair mode on, 14 / 18 cm), ascento_stairs_v5 drops from 67.4 /
# 61.8 % to 63.4 / 45.6 % and ascento_stairs_v6 from 68.4 / 66.6 % to 57.4 / 53.0 %, and v6
# fails the demo, which commands exactly this. A quarter of the episodes now start with 0.5-2 s
# of hold (goal at the spawn, stair mode off), then get their goal and stair mode and the full T.
task:
  hold_then_go_fraction: 0.25
  hold_then_go_s: [0.5, 2.0]
