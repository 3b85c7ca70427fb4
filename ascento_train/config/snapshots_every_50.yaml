# Keep a snapshot every 50 iterations (stairs_anneal.yaml: 100): a short resumed run, read with
# `./run select`, then has enough snapshots to choose from.
run:
  snapshot_every_iterations: 50
