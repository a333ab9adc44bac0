# trainer/configs/stand.yaml with its clip in the fuzzer's scratch folder (motion.csv, labels.csv)
seed: 2
iterations: 400
output: policies/stand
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
  fall_tilt: 0.8
transport: {vendor: cyclonedds, domain_id: 7}
motions:
  - name: stand
    motion: motion.csv
    labels: labels.csv
    fps: 30
    start_s: 0.5
    end_s: 2
    scene: flat
