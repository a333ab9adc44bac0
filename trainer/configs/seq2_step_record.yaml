# Seq 2's first step-up (onto its 0.33 m box, 5 s) under the suite's 0.25 m fall rule, for recording
# the MPC over a policy as the teacher where the policy falls (see student_anchor4.yaml). Not a training run.
seed: 4
iterations: 6000
output: /tmp/scenebot_seq2_step_record  # unused by scenebot mpc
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
  root_assist: {scale: 0.3, from_iteration: 0, until_iteration: 1500}
motions:
  - name: climb_seq_2_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    end_s: 5
