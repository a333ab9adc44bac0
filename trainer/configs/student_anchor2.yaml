# student_anchor with the sits anchored too (it lost them past 600 iterations, 0/2 from 799) and run
# to 1,200 iterations: 299's own actions around its runs of seq 0's first 7 s, both carries and the
# four training sits (anchor_sits_record.yaml, 3 runs each, noise 0.05) kept at weight 1.
#   scenebot mpc anchor_sits_record.yaml --prior ../policies/student_iter/policy_best.safetensors \
#       --rollouts 2 --horizon 0.02 --knots 2 --noise 0 --feedback 0 --balance 0 --object-weight 0 \
#       --threads 1 --demos ../policies/student_anchor2/demonstrations.npz --demo-runs 3 --demo-noise 0.05
#   (6,860 steps, 9 s)
#   scenebot train trainer/configs/student_anchor2.yaml     # ../policies/student_anchor2
# 2026-12-25: 1,200 iterations, 1.84 M samples, 12.1 min: every category at 10 of 48 snapshots, 4 in
# a row (99-174: seq 0's 7 s excerpt and step-up, the mirrored carry, both sits, 5-6/10 free); sit
# 2/2 at all 48, terrain at 19, object at 21. policy_best = 99 (free 6/10, terrain 2/5, object 1/2,
# sit 2/2), the first of the four. With seed 6 (otherwise the same): every category at 7 of 48
# snapshots, at most 2 in a row, terrain at 13, sit 2/2 at all 48.
# The ablations with this recipe (README "The ablations with the student's recipe"):
#   scenebot train trainer/configs/student_anchor2.yaml --ablation no-foot-label -o trainer/policies/student_anchor2_nofoot
#   (2026-12-25: terrain at 4 of 48 snapshots; seed 6, `--seed 6`: 19 of 48; policy_best 649: 5/10, 0/5, 1/2, 2/2)
#   scenebot train trainer/configs/student_anchor2.yaml --ablation no-label -o trainer/policies/student_anchor2_nolabel
#   (2026-12-25: the carry at 4 of 48 snapshots; seeds 6, 7: 16, 10 of 48, this recipe's seeds 5-7 21, 18, 12;
#   policy_best 899: 6/10, 2/5, 1/2, 2/2)
seed: 5
iterations: 1200
output: ../policies/student_anchor2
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
