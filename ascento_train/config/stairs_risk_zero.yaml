# Overlaid after stairs_risk.yaml (and the anneal overlays): no one-off fall penalty, as in the
# paper (its reward table lists none) and legged_gym's default. Trained with in runs/a20
# (2026-12-20, 9601-10336 only): it slid as fast as runs/a19 (docs/training.md).
# Why: v10 resumed with the anneal slid in four runs whatever its knobs (runs/a16-a19: std floor
# 0.12 or 0.15, KL target 0.005 or 0.01, 48 or 24 steps per env; docs/training.md), and in the
# two long ones the stairs columns' curriculum level and the training's fall fraction fell
# together (runs/a17: level 4.1 -> 3.3, falls 0.26 -> 0.15; runs/a19: 3.7 -> 3.0, 0.22 -> 0.17):
# the policy turns cautious. A small push: by
# stairs_risk.yaml's own estimate (a success gains ~2.6 over waiting at the bottom, a fall loses
# the ~7.4 of reward #1 plus the penalty) an attempt pays from a ~78 % success chance at -2 and
# from ~74 % at 0. Going the other way (-10, runs/a10) made the actor stop attempting the steps.
rewards:
  termination: 0.0
