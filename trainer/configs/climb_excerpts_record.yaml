# Four excerpts of the climbs under the suite's 0.25 m fall rule, for recording the MPC's
# demonstrations (scenebot mpc ... --demos; see student_iter2.yaml): the two step-ups of
# climb_steps_record.yaml and seq 2's two hard parts, where every controller fell on the whole
# sequence: from its first box (0.33 m) onto the second (0.70 m, hands on it at 5.4 s, up by 8.5 s), and the way down (13-19 s).
# Each excerpt starts on the reference pose at its start_s, on the box the reference stands on. Not a
# training run.
seed: 4
iterations: 6000
output: /tmp/scenebot_climb_excerpts_record  # unused by scenebot mpc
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
  - name: climb_seq_2_up2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    start_s: 4.5
    end_s: 11
  - name: climb_seq_2_down
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    start_s: 12
    end_s: 20
