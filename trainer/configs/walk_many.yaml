# General walking (issue #17): one policy for eight flat LAFAN1 excerpts of subjects 1-4 (walks with
# turns and a run, Unitree's G1 retargets) and their left/right mirrors, 16 clips, from scratch.
# The suite's free-space excerpts (walk1_subject2 16-26 s, walk2_subject3 4-14 s) are left out;
# walk1_subject1 0-12 s, the suite's first free sequence, is the training walk.
#   scenebot train trainer/configs/walk_many.yaml      (resumes from trainer/policies/walk_many/checkpoint.pt)
# Settings: BeyondMimic's PPO and rewards (KL-adaptive rate from 1e-3, body terms in the
# anchor-aligned world frame), its start noise and pushes (env.start_noise, env.pushes: on by
# default), observations relative to the reference only (layout 2, then 3), no root assist; an episode
# also ends when the root drifts from the reference horizontally: 0.5 m for iterations 0-7952, then
# 0.3 m (the first phase walked every walk to its end with a root error of 0.27-0.35 m, 0.89 m at
# worst: the weight-0.5 root-position term alone did not keep it on the path). Judged by the worst
# of the last 4 deterministic evaluations of every clip (policy_best.safetensors) to iteration
# 15,074; from there on of the held-out `validation` clips (no training clip, no suite sequence:
# judging on the training clips picked checkpoints that walk them but fall on unseen walks), with
# seven more takes appended to `motions` (30 clips): walks of subjects 3-4, runs and dances, whose
# suite stretches the policy fell on. A joint-position reward term since iteration 38,850; the
# observation layout 3 (the arms' joint references in the command) since 49,260, the layout-2
# checkpoint's networks carried over by segment (the new inputs' weights 0). policy_best 35,899
# is a layout-2 file: it plays on its own table.
seed: 1
iterations: 100000
output: ../policies/walk_many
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
motions:
  - {name: walk1_subject1, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12, mirror: true}
  - {name: walk1_subject1_b, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 30, end_s: 60, mirror: true}
  - {name: walk1_subject2_b, motion: "data:g1_lafan1_csv/walk1_subject2.csv", fps: 30, start_s: 40, end_s: 70, mirror: true}
  - {name: walk2_subject1, motion: "data:g1_lafan1_csv/walk2_subject1.csv", fps: 30, start_s: 5, end_s: 35, mirror: true}
  - {name: walk2_subject3_b, motion: "data:g1_lafan1_csv/walk2_subject3.csv", fps: 30, start_s: 30, end_s: 60, mirror: true}
  - {name: walk3_subject2, motion: "data:g1_lafan1_csv/walk3_subject2.csv", fps: 30, start_s: 5, end_s: 35, mirror: true}
  - {name: walk4_subject1, motion: "data:g1_lafan1_csv/walk4_subject1.csv", fps: 30, start_s: 5, end_s: 35, mirror: true}
  - {name: run2_subject1, motion: "data:g1_lafan1_csv/run2_subject1.csv", fps: 30, start_s: 10, end_s: 25, mirror: true}
  # added at iteration 15,074 (a resumed run starts these fresh; clips may only be appended)
  - {name: walk3_subject3, motion: "data:g1_lafan1_csv/walk3_subject3.csv", fps: 30, start_s: 5, end_s: 65, mirror: true}
  - {name: walk2_subject4_b, motion: "data:g1_lafan1_csv/walk2_subject4.csv", fps: 30, start_s: 60, end_s: 90, mirror: true}
  - {name: walk3_subject4_b, motion: "data:g1_lafan1_csv/walk3_subject4.csv", fps: 30, start_s: 60, end_s: 90, mirror: true}
  - {name: run1_subject2_b, motion: "data:g1_lafan1_csv/run1_subject2.csv", fps: 30, start_s: 40, end_s: 60, mirror: true}
  - {name: run2_subject4_b, motion: "data:g1_lafan1_csv/run2_subject4.csv", fps: 30, start_s: 40, end_s: 55, mirror: true}
  - {name: dance1_subject1, motion: "data:g1_lafan1_csv/dance1_subject1.csv", fps: 30, start_s: 10, end_s: 40, mirror: true, weight: 0.5}
  - {name: dance2_subject1, motion: "data:g1_lafan1_csv/dance2_subject1.csv", fps: 30, start_s: 10, end_s: 40, mirror: true, weight: 0.5}
# held out: other stretches of takes, and a take (dance1_subject3), that neither training nor the suite plays
validation:
  - {name: walk1_subject2_c, motion: "data:g1_lafan1_csv/walk1_subject2.csv", fps: 30, start_s: 80, end_s: 95}
  - {name: walk3_subject1_c, motion: "data:g1_lafan1_csv/walk3_subject1.csv", fps: 30, start_s: 60, end_s: 75}
  - {name: run1_subject2_c, motion: "data:g1_lafan1_csv/run1_subject2.csv", fps: 30, start_s: 80, end_s: 90}
  - {name: dance1_subject3, motion: "data:g1_lafan1_csv/dance1_subject3.csv", fps: 30, start_s: 20, end_s: 30}
