# ascento distill: two teachers (stair mode on / off) into one actor, DAgger on the training task.
# Every key is typed and described in ascento_train/distill.py (DistillConfig).
num_envs: 512
num_steps_per_env: 48
learning_rate: 1.0e-4
minibatch_size: 4096
updates_per_iteration: 20
buffer_iterations: 20
exploration_std: 0.05
max_grad_norm: 1.0
snapshot_every_iterations: 25
save_interval_s: 180.0
