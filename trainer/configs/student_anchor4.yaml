# student_anchor2's recipe once more, from its policy_best (99: seq 0's excerpt and step-up, the
# mirrored carry, both sits) over its last networks (1,200), with two sets of demonstrations kept at
# weight 1: 99's own actions around its own runs of anchor_sits_record.yaml's clips (its anchor,
# 6,988 steps, 9 s), and the MPC over 99 on seq 2's first step-up, where 99 falls at 3.58 s and the
# MPC over it reaches the end in 3 of 3 noisy runs (the teacher, 747 steps, 77 s):
#   scenebot mpc anchor_sits_record.yaml --prior ../policies/student_anchor2/policy_best.safetensors \
#       --rollouts 2 --horizon 0.02 --knots 2 --noise 0 --feedback 0 --balance 0 --object-weight 0 \
#       --threads 1 --demos ../policies/student_anchor4/demonstrations.npz --demo-runs 3 --demo-noise 0.05
#   scenebot mpc seq2_step_record.yaml --prior ../policies/student_anchor2/policy_best.safetensors \
#       --rollouts 32 --horizon 0.8 --knots 5 --noise 0.1 --feedback 0 --balance 0 --threads 2 \
#       --demos ../policies/student_anchor4/seq2_step_mpc.npz --demo-runs 3 --demo-noise 0.05
#   scenebot train trainer/configs/student_anchor4.yaml     # ../policies/student_anchor4
# (The MPC over 99 on the unmirrored carry falls, 2.2-4.7 s of 6.48: no teacher for it.)
# 2026-12-25: 1,200 iterations, 1.84 M samples, 13 min: worse than student_anchor2. Every category
# at 2 of 48 snapshots (349, 649), terrain at 8 (student_anchor2: 19): seq 2's step-up now at 4
# (never before in this recipe), but seq 0's step-up at 4 (19) and its 7 s excerpt at 1 (12); the
# mirrored carry at 15 (21), sit 2/2 at all 48: seq 2's step-up learned, seq 0's lost. One run:
# whether the teacher or the new start (99's actor over 1,200's critic) costs seq 0's is not separated.
# Only its config, metrics and the recordings' logs are kept (the demonstrations are reproducible
# in 90 s by the two commands above; the networks are not worth keeping).
seed: 5
iterations: 1200
output: ../policies/student_anchor4
init_from: ../policies/student_anchor2/checkpoint.pt
init_actor_from: ../policies/student_anchor2/policy_best.safetensors
demonstrations: [../policies/student_anchor4/demonstrations.npz, ../policies/student_anchor4/seq2_step_mpc.npz]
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
