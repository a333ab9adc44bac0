# anchor_sits_record.yaml's clips and the three training walks with their mirrors, for
# student_anchor3.yaml: the policy's own actions around its own runs. Recorded with the MPC reduced to its zero plan over the policy (2 rollouts, no
# knot noise: the action is the policy's), noise on the executed actions only (DART): the policy's
# own actions on the states around its own runs. Not a training run.
seed: 4
iterations: 6000
output: /tmp/scenebot_anchor_all_record  # unused by scenebot mpc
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
  fall_height_error_m: 0.25
motions:
  - name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 7
  - name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
  - {name: sit_0.30, generate: sit, seat_height_m: 0.30}
  - {name: sit_0.36, generate: sit, seat_height_m: 0.36}
  - {name: sit_0.42, generate: sit, seat_height_m: 0.42}
  - {name: sit_0.45, generate: sit, seat_height_m: 0.45}
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, mirror: true}
  - {name: walk2_subject1, motion: "data:g1_lafan1_csv/walk2_subject1.csv", fps: 30, start_s: 5, end_s: 35, mirror: true}
  - {name: walk3_subject2, motion: "data:g1_lafan1_csv/walk3_subject2.csv", fps: 30, start_s: 5, end_s: 35, mirror: true}
