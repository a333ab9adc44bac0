# The second round of climb_iter (issues #18, #19 item 4): the MPC over climb_iter's policy_best
# (1,099) records the two step-ups again (demonstrations.npz beside the run, recorded by
#   scenebot mpc climb_steps_record.yaml --prior ../policies/climb_iter/policy_best.safetensors \
#       --rollouts 32 --horizon 0.8 --knots 5 --noise 0.1 --feedback 0 --balance 0 \
#       --demos ../policies/climb_iter2/demonstrations.npz --demo-runs 3 --demo-noise 0.05
# : 1,327 steps, 3 of 6 runs to the end), cloned into climb_iter's last networks (3,000) and kept
# in every update. The outcome
# (2026-12-25, 2,000 iterations, 3.1 M samples, 16 min): a terrain success at 12 of 78 snapshots
# (climb_iter: 29 of 117), 3/5 at two (1,099, 1,524): the second round did not improve on the first.
# ../policies/climb_iter2 keeps its demonstrations, metrics and curves (no checkpoint).
#   scenebot train trainer/configs/climb_iter2.yaml     # ../policies/climb_iter2, from the start
seed: 4
iterations: 2000
output: ../policies/climb_iter2
init_from: ../policies/climb_iter/checkpoint.pt
demonstrations: ../policies/climb_iter2/demonstrations.npz
demonstration_epochs: 50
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
