# The no-foot-label ablation of student_anchor2 (issue #18): the same start, anchor, PPO and
# budget, with the feet's contact labels zeroed in the policy's observation (env.no_foot_labels; the
# anchor's demonstrations, recorded with labels, get them zeroed too: they are read as this run
# reads its own). Its control is student_anchor2 itself (seeds 5 and 6), the recipe whose students
# climb (terrain at 19 and 13 of 48 snapshots). The start, student_iter's 299, was trained with
# labels: this measures whether 1.84 M samples of PPO relearn the climbs without foot labels, not
# a policy that never had them.
#   scenebot train trainer/configs/student_anchor2_nofoot.yaml     # ../policies/student_anchor2_nofoot
# 2026-12-25: 1,200 iterations, 1.84 M samples, 12.0 min: terrain at 4 of 48 snapshots (49, 74, 99,
# 1,024; student_anchor2: 19 and 13 for seeds 5 and 6), object at 18, sit 2/2 at all 48, free 5.56
# of 10. policy_best = 649 (free 5/10, terrain 0/5, object 1/2, sit 2/2).
seed: 5
iterations: 1200
output: ../policies/student_anchor2_nofoot
init_from: ../policies/student_iter/checkpoint.pt
init_actor_from: ../policies/student_iter/policy_best.safetensors
demonstrations: ../policies/student_anchor2/demonstrations.npz
demonstration_epochs: 1
demonstration_weight: 1.0
checkpoint_every: 25
eval_every: 50
envs: 64
threads: 2
steps_per_env: 24
ppo:
  hidden: [512, 256, 128]
  learning_rate: 3.0e-4
  desired_kl: 0.005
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
  no_foot_labels: true
  start_noise: true
  pushes: true
  action_rule: reference_offset
  max_root_drift_m: 0.3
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
    weight: 4
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    weight: 4
    end_s: 7
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_0_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    weight: 4
    end_s: 5
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    weight: 4
    end_s: 5
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_up2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    weight: 4
    start_s: 4.5
    end_s: 11
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_down
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    weight: 4
    start_s: 12
    end_s: 20
    teacher: ../policies/climb_iter/policy_best.safetensors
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
