# The carrying expert (issue #18 item 5): the OMOMO large-box carry (holosoma's G1 retarget) and
# its left/right mirror, the box rebuilt from the hands by the reconstruction at every start (into
# OUTPUT/scenes/), started from the walking policy's networks (walk_many, layout 3), the root
# assist holding the robot while it learns to bend over and lift, fading out by iteration 3,000.
# The magic force carries the box until both hands hold it for 0.1 s, then lets go for good; the
# suite's object rule asks that the hands then keep it within 0.2 m of its trajectory to the end
# of the grasp. The shared data holds one carry, so it is trained and judged on that take (and
# its mirror); the walk stays in the batch.
#   scenebot train trainer/configs/carry.yaml           # ../policies/carry, resumes from its checkpoint
seed: 6
iterations: 20000
output: ../policies/carry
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
  root_assist: {scale: 0.5, from_iteration: 0, until_iteration: 3000}
motions:
  - name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
    weight: 2
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, weight: 0.5}
validation:
  - name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
