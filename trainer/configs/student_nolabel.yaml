# The "no label" ablation (issue #18 item 6) with the student's recipe and budget: student.yaml's
# clips, teachers and PPO settings, its 3,500 DAgger iterations, but the contact labels zeroed in
# the student's observation (env.no_labels); the experts, trained with labels, read the unablated
# observation (rl::RolloutEngine::set_teachers). One difference from the student's run: the
# carrying expert teaches the carry from the first iteration (the student's got it at 2,025, when
# its DAgger phase was extended). 75 PPO iterations after, so that the snapshots 3,224-3,549 can be
# judged as the student's were.
#   scenebot train trainer/configs/student_nolabel.yaml     # ../policies/student_nolabel
# 2026-12-25: 3,575 iterations, 5.49 M samples, 30 min. Over the snapshots 3,224-3,549: free 6.2
# of 10 on average, terrain 0, the carry at 4 of 14, sits 2/2 at all 14; policy_best 1,749 (free
# 7/10, object 1/2, sit 2/2). Its control (student_control.yaml): the carry at 0 of 14 (seed 6: 4) - no separation.
# A second seed, from the repository root (2026-12-25; 5.49 M samples):
#   scenebot train trainer/configs/student_nolabel.yaml --seed 6 -o trainer/policies/student_nolabel_s6
# Over the snapshots 3,224-3,549: free 6.0 of 10, the carry at 5 of 14 (from perturbed starts 38 of 280 runs), sits
# 2/2 at all 14; policy_best 2,249 (free 7/10, object 1/2, sit 2/2); 32 min.
seed: 5
iterations: 3575
distill_iterations: 3500
output: ../policies/student_nolabel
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
  epochs: 4
  minibatches: 4
  init_noise_std: 0.15
  torch_threads: 2
env:
  randomization: false
  start_noise: true
  pushes: true
  action_rule: reference_offset
  max_root_drift_m: 0.3
  no_labels: true
motions:
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, mirror: true,
     teacher: ../policies/sit/policy_best.safetensors}
  - {name: walk2_subject1, motion: "data:g1_lafan1_csv/walk2_subject1.csv", fps: 30, start_s: 5, end_s: 35, mirror: true,
     teacher: ../policies/sit/policy_best.safetensors}
  - {name: walk3_subject2, motion: "data:g1_lafan1_csv/walk3_subject2.csv", fps: 30, start_s: 5, end_s: 35, mirror: true,
     teacher: ../policies/sit/policy_best.safetensors}
  - {name: sit_0.30, generate: sit, seat_height_m: 0.30, teacher: ../policies/sit/policy_best.safetensors}
  - {name: sit_0.36, generate: sit, seat_height_m: 0.36, teacher: ../policies/sit/policy_best.safetensors}
  - {name: sit_0.42, generate: sit, seat_height_m: 0.42, teacher: ../policies/sit/policy_best.safetensors}
  - {name: sit_0.45, generate: sit, seat_height_m: 0.45, teacher: ../policies/sit/policy_best.safetensors}
  - name: climb_seq_2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    teacher: ../policies/climb/policy_best.safetensors
  - name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 7
    teacher: ../policies/climb/policy_best.safetensors
  - name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
    weight: 3
    teacher: ../policies/carry/policy_best.safetensors
validation:
  - {name: walk1_subject2_c, motion: "data:g1_lafan1_csv/walk1_subject2.csv", fps: 30, start_s: 80, end_s: 95}
  - {name: sit_0.33, generate: sit, seat_height_m: 0.33}
  - name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
  - name: climb_seq_1
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"
    fps: 120
