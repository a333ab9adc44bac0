# The sitting expert (issue #18 item 5): generated sits on seats of 0.30-0.45 m (the suite's 0.33 and
# 0.38 m held out), started from the walking policy's networks (walk_many, layout 3), the root
# assist holding the robot while it learns the new clips and fading out by iteration 600. The
# walk stays in the batch so the expert keeps its feet under it between sits.
#   scenebot train trainer/configs/sit.yaml             # ../policies/sit, resumes from its checkpoint
seed: 3
iterations: 20000
output: ../policies/sit
init_from: ../policies/walk_many/checkpoint.pt
checkpoint_every: 25
eval_every: 50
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
  max_root_drift_m: 0.3
  root_assist: {scale: 0.3, from_iteration: 0, until_iteration: 600}
motions:
  - {name: sit_0.30, generate: sit, seat_height_m: 0.30}
  - {name: sit_0.36, generate: sit, seat_height_m: 0.36}
  - {name: sit_0.42, generate: sit, seat_height_m: 0.42}
  - {name: sit_0.45, generate: sit, seat_height_m: 0.45}
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, weight: 0.5}
validation:
  - {name: sit_0.33, generate: sit, seat_height_m: 0.33}
  - {name: sit_0.38, generate: sit, seat_height_m: 0.38}
