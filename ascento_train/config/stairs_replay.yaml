# Three in ten of a stairs column's training episodes replay a lower level (2026-12-24; runs/a65).
# Why: the curriculum leaves the low steps behind. In v25's checkpoint (runs/a64's 20600) the
# stairs envs sat at levels 5-9 (single steps of 19-30 cm), one of 220 below 19 cm, and v25 climbs
# 14 cm in 84.3 % against 88.5 / 88.6 % at 18 / 22 cm (2000 trials), its thigh contacts ending
# 12.8 % of its 14 cm trials. A replay episode plays a level drawn uniformly below the
# env's own and does not move the curriculum (ascento_train.curriculum.Curriculum.episode_levels).
# Outcome (runs/a65, 803 iterations from v25): 14 cm 86.0 % (2000 trials, clean; v25 84.3),
# thigh touched 10.4 % (v25 13.0 %); the sum of the clean and disturbed 300-trial means no better
# than v25's. Not shipped; kept for the record (docs/training.md, "runs/a65").
terrain:
  stairs_replay_fraction: 0.3
