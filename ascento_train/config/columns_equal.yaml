# Applied after stairs_focus.yaml: every column gets the same share of the envs again, and
# the run keeps the rest of stairs_focus (10 single-step rows, stair mode on other terrains,
# the wheel air-time reward, the action-std floor).
# runs/a9 (six overlays, stairs columns weighted 2:1) climbed more but lost the other terrains
# with stair mode off (92.7 -> 80-87 %); runs/a10 (stairs_risk left out) lost both
# (docs/training.md). This overlay keeps stairs_risk's fall penalty and gives the other
# terrains back their share of the batch.
terrain:
  column_env_weights: []
