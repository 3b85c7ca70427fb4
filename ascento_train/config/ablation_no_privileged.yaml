name: ascento_stairs_no_privileged
ablation:
  no_privileged: true
