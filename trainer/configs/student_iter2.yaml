# student_iter fine-tuned for consistency (issue #18: every category at consecutive snapshots, not at
# hand-picked ones) and for seq 2's hard parts: from student_iter's last networks (1,000), half the
# step (learning rate 3e-4, desired KL 0.005) and the demonstrations held twice as hard (weight 0.5).
# The MPC over student_iter's policy_best (299) records four climb excerpts (demonstrations.npz beside
# the run, its log in demonstrations.log):
#   scenebot mpc climb_excerpts_record.yaml --prior ../policies/student_iter/policy_best.safetensors \
#       --rollouts 32 --horizon 0.8 --knots 5 --noise 0.1 --feedback 0 --balance 0 \
#       --demos ../policies/student_iter2/demonstrations.npz --demo-runs 3 --demo-noise 0.05
# and seq 2's two hard parts join the training clips (its climb onto the 0.70 m box, its way down).
# 2026-12-25: 1,000 iterations, 1.54 M samples, 10.6 min: terrain at 1 of 40 snapshots (24), object
# 1/2 at 15, sit 2/2 at all, free 4-7/10: the start (student_iter's last) had terrain 0/5 already.
#   scenebot train trainer/configs/student_iter2.yaml     # ../policies/student_iter2, resumes from its checkpoint
seed: 5
iterations: 1000
output: ../policies/student_iter2
init_from: ../policies/student_iter/checkpoint.pt
demonstrations: ../policies/student_iter2/demonstrations.npz
demonstration_epochs: 50
demonstration_weight: 0.5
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
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 7
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_0_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 5
    weight: 1.5
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    end_s: 5
    weight: 1.5
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_up2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    start_s: 4.5
    end_s: 11
    weight: 1.5
    teacher: ../policies/climb_iter/policy_best.safetensors
  - name: climb_seq_2_down
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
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
