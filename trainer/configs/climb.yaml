# The climbing expert (issue #18 item 5): the holosoma climbs, their boxes rebuilt by the hindsight
# reconstruction at every start (into OUTPUT/scenes/), started from the walking policy's networks
# (walk_many, layout 3), the root assist holding the robot while it learns to step up and fading
# out by iteration 3,000, and a fall only past 0.4 m of height error (the suite's 0.25 m ends a
# step-up the moment the reference's foot rises over the box edge and the robot's lags: the first
# try, with 0.25 m and the assist to 1,500, kept 1 s episodes and 2.3 s on seq 2 for 2,100 iterations). Trained on seq 2 (onto a 0.36 m box, then a 0.72 m one, and down) and
# seq 0's first 7 s (its later stretches fail `scenebot check`: a right foot over 5 cm above its
# box); judged on seq 1 (held out) and seq 2. The walk stays in the batch so the expert keeps
# its feet under it on the floor.
#   scenebot train trainer/configs/climb.yaml           # ../policies/climb, resumes from its checkpoint
seed: 4
iterations: 20000
output: ../policies/climb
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
  fall_height_error_m: 0.4
  root_assist: {scale: 0.5, from_iteration: 0, until_iteration: 3000}
motions:
  - name: climb_seq_2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    weight: 3
  - name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 7
    weight: 1
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, weight: 0.5}
validation:
  - name: climb_seq_1
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"
    fps: 120
  - name: climb_seq_2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
