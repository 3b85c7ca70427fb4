# On top of the v7-v9 overlays, for the non-spinning fine-tune (models/checkpoints/ascento_nospin_wip),
# resumed at iteration 16406 (runs/v22). At rewards.yaw_rate -0.05 the deterministic actor still
# yaws at a median 1.35-1.6 rad/s over a trial; on a 5 cm step with stair mode on its heading
# wanders by 1-3 rad within 2-3 s and it turns away from the step (probe, 2026-12-18, snapshot
# 16200: 32 % of the trials never come within 0.25 m of the riser, 9.5 % drive off the tile). The spawn faces the
# step, so a climb needs no turn at all: a 4x higher cost on the yaw rate. At -0.2 a 90 deg turn
# at 1 rad/s costs 0.3, a whole 6 s trial at 1.5 rad/s 2.7 (reward #1's best is 10).
rewards:
  yaw_rate: -0.2
