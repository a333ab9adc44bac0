# One walk (issue #17's A/B recipe): 12 s of LAFAN1 walk1_subject1 (Unitree's G1 retarget) on flat
# ground, from scratch, with the learning fixes: the KL-adaptive rate (rsl_rl's KL), observations
# relative to the reference only (layout 2), body rewards in the anchor-aligned world frame,
# BeyondMimic's start noise and pushes. `scenebot train trainer/configs/walk.yaml [--iterations N]`;
# `env.action_rule` is the A/B's switch (docs/TRAINING.md). The general walking policy is
# trainer/configs/walk_many.yaml. (The layout-1 walk policy of iterations 0-14483 and its
# history are in git before this file's rewrite.)
seed: 1
iterations: 20000
output: ../policies/walk
checkpoint_every: 25
eval_every: 25
envs: 64
threads: 2
steps_per_env: 24
ppo:
  hidden: [512, 256, 128]
  learning_rate: 1.0e-3
  desired_kl: 0.01
  clip: 0.2
  entropy: 0.005
  gamma: 0.99
  lambda: 0.95
  epochs: 2
  minibatches: 2
  init_noise_std: 0.5
  torch_threads: 2
env:
  randomization: false
  start_noise: true
  pushes: true
  action_rule: reference_offset
  max_root_drift_m: 0.5
motions:
  - name: walk1_subject1
    motion: data:g1_lafan1_csv/walk1_subject1.csv
    fps: 30
    start_s: 0
    end_s: 12
    scene: flat
