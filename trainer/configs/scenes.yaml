# The paper's four categories in one policy (issue #8's sim-to-sim table and its ablations):
# free-space walking, climbing onto boxes, carrying a large box and sitting, each scene rebuilt
# from its motion by the hindsight reconstruction at startup (into OUTPUT/scenes/). Starts from the
# walking policy's networks (init_from; the walk recipe's iteration 14482), so the main policy and
# its ablations share a starting point and a budget (4,000 iterations, 4.6 M samples each):
#   scenebot train trainer/configs/scenes.yaml                                   # ../policies/scenes
#   scenebot train trainer/configs/scenes.yaml --ablation no-label -o trainer/policies/scenes_no_label
#   scenebot train trainer/configs/scenes.yaml --ablation no-foot-label -o trainer/policies/scenes_no_foot_label
#   scenebot train trainer/configs/scenes.yaml --ablation local -o trainer/policies/scenes_local
# Each resumes from its output's checkpoint. The clips overlap the evaluation suite's: the shared
# data holds one climbing and one carrying take, so those two are trained and evaluated on the
# same take; the walks and the seats of the suite are held out (other subjects, other heights).
# History of the committed runs (the same for all four; scenes are rebuilt at every start, so they
# follow the reconstruction of the binary that ran): iterations 0-2000 with the carried box of
# commit 2a1af58 (0.18 m tall, centred between the hands); 2000-4000 with e6c9ffa's (0.35 m,
# resting on the floor at the pick-up, held clear of the body; main and no-label also ran about
# 135 iterations with ff76cce's in between). The assist ended at iteration 1000.
seed: 2
iterations: 4000
output: ../policies/scenes
init_from: ../policies/walk_many/checkpoint.pt
checkpoint_every: 25
eval_every: 100
envs: 48
threads: 1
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
  torch_threads: 1
env:
  randomization: false
  max_root_drift_m: 0.6
  # the assist holds the robot on the new clips while the policy learns them, then lets go
  root_assist: {scale: 0.3, from_iteration: 0, until_iteration: 1000}
motions:
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12}
  - name: climb_seq_1
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"
    fps: 120
    weight: 2
  - name: largebox_003
    reconstruct: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
    weight: 2
  - {name: sit_0.36, generate: sit, seat_height_m: 0.36}
  - {name: sit_0.42, generate: sit, seat_height_m: 0.42}
