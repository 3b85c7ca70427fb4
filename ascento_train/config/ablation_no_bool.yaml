name: ascento_stairs_no_bool
ablation:
  no_bool: true
