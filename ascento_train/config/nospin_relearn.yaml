# On top of the v7-v9 overlays, for the non-spinning fine-tune (models/checkpoints/ascento_nospin_wip),
# resumed at iteration 16253 (runs/v21). After the warm start removed v9's spin, iterations
# 15375-16253 left the stairs columns at level 0.6-1.0 (the 5 and 8 cm single steps) with 24-50 %
# success in training; deterministic, stair mode on, 200 trials: 36.5 % at 5 cm; 32 % of the
# trials never come within 0.25 m of the riser. v9's climb was built on its spin, so a new one has to be
# found: sample wider (std floor 0.22 -> 0.35) and pay for entropy again (0.001 -> 0.005, the
# base config's value).
ppo:
  min_action_std: 0.35
  entropy_coef: 0.005
# Outcome (runs/v21, iterations 16254-16406, 2026-12-18): no change on the stairs columns (level
# 0.7-0.9, 26-47 % success in training); the other columns went from 79-96 % (runs/v20) to 68-94 %
# with the wider sampling. Not used after it; see nospin_heading.yaml.
