# The climbing expert with the MPC's step-ups cloned first (issues #18, #19 item 4): climb.yaml's
# clips and each climb's first step-up as an excerpt (seq 0 and seq 2, 5 s, weight 1.5), started
# from the climbing expert's networks (trainer/policies/climb, 4,463), and before the first
# iteration 100 epochs of behaviour cloning on six noisy MPC runs of the two step-ups
# (demonstrations.npz: 1,031 steps, 64 rollouts x 0.8 s, 5 knots, noise 0.05, recorded under
# climb.yaml's 0.4 m fall rule by
#   scenebot mpc STEPS.yaml --rollouts 64 --horizon 0.8 --knots 5 --threads 2 \
#       --demos demonstrations.npz --demo-runs 3 --demo-noise 0.05
# on a config of the two excerpts), the root assist 0.3 fading out by iteration 1,500.
#   scenebot train trainer/configs/climb_mpc.yaml       # ../policies/climb_mpc, resumes from its checkpoint
seed: 4
iterations: 6000
output: ../policies/climb_mpc
init_from: ../policies/climb/checkpoint.pt
demonstrations: ../policies/climb_mpc/demonstrations.npz
demonstration_epochs: 100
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
