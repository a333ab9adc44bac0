# A standing policy for the deployment loop's end-to-end test (issue #7) and the robot's first
# hardware step: hold the default pose under pushes, friction, mass and centre-of-mass changes and
# an action delay (domain randomization on). `scenebot train trainer/configs/stand.yaml`.
seed: 2
iterations: 400
output: ../policies/stand
checkpoint_every: 25
envs: 48
threads: 2
steps_per_env: 24
ppo:
  hidden: [512, 256, 128]
  epochs: 2
  minibatches: 2
  init_noise_std: 0.5
  torch_threads: 2
env:
  randomization: true
motions:
  - name: stand
    motion: ../../deploy/motions/stand.csv
    fps: 30
    scene: flat
