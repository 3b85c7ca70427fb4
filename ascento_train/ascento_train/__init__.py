"""Training, export and evaluation of the stair-climbing actor (the paper method, in MuJoCo)."""
