# climb_mpc.yaml with the MPC's step-ups kept in every update (issues #18, #19 item 4): the same
# clips, start (the climbing expert's networks, 4,463) and 100 epochs of cloning on climb_mpc's six
# noisy MPC step-up runs (trainer/policies/climb_mpc/demonstrations.npz), and then DAPG's cloning term
# beside PPO's surrogate in every update (demonstration_weight): climb_mpc, cloned once, unlearned
# the step once PPO had moved on. The outcome (2026-12-25, 4,000 iterations, 6.1 M samples, 28 min):
# no terrain success at any of 159 snapshots (docs/TRAINING.md "Demonstrations kept in every
# update"); ../policies/climb_dapg keeps its metrics and curves only, no checkpoint to resume.
#   scenebot train trainer/configs/climb_dapg.yaml      # ../policies/climb_dapg, from the start
seed: 4
iterations: 4000
output: ../policies/climb_dapg
init_from: ../policies/climb/checkpoint.pt
demonstrations: ../policies/climb_mpc/demonstrations.npz
demonstration_epochs: 100
demonstration_weight: 0.2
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
  root_assist: {scale: 0.3, from_iteration: 0, until_iteration: 1500}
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
  - name: climb_seq_0_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 5
    weight: 1.5
  - name: climb_seq_2_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    end_s: 5
    weight: 1.5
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
