# Proof of learning (issue #6): stand, then track 12 s of LAFAN1 walking (Unitree's G1 retarget)
# on flat ground. `scenebot train trainer/configs/walk.yaml` resumes from trainer/policies/walk/checkpoint.pt,
# so the budget can be spent over several runs. BeyondMimic's PPO settings except:
# - 2 epochs x 2 minibatches (not 5 x 4): on 2 CPU cores one epoch over a sample costs about what
#   collecting a fresh sample costs (0.14 vs 0.15 ms), so fresh samples beat reuse;
#   iterations 0-140 of the committed run used 5 epochs;
# - an initial noise std of 0.5 (at 1.0 the action-rate penalty of pure noise outweighs all
#   tracking terms for hundreds of iterations at this batch size);
# - from iteration 3000 on, an episode ends when the root drifts from the reference horizontally:
#   the first 3000 iterations learnt to balance and step but not to follow the path (root error
#   2.8 m), which costs only the small root-position term. A first 1050 iterations with it (not
#   committed) cut the training clip's survival from 11.9 s to 1.8 s (root error 0.53 m while up):
#   the policy has to relearn to walk along the path, which needs more samples than one session
#   on 2 shared cores gave;
# - so from iteration 3000 on, the root assist (DESIGN.md "Training on CPU") pulls the pelvis toward
#   the reference, with the drift limit at 0.6 m: the policy learns to walk along the path while the
#   assist keeps it there, then on its own. Iterations 3000-4500 annealed it from 0.5 to 0
#   (iteration 6000: 6.4 s of the clip, root error 0.43 m); 6000-9000 from 0.3 to 0 (iteration 9250:
#   7.0 s; 12000: 1.2 s: the deterministic policy's survival swings between checkpoints); from 12000
#   a third pass below, with an evaluation at every checkpoint (eval_every) keeping the best policy:
#   iteration 13849 walks 10.98 of the 11.98 s (policy_best.safetensors; body error 5.2 cm, root
#   error 0.51 m).
seed: 1
iterations: 20000
output: ../policies/walk
checkpoint_every: 25
eval_every: 25
envs: 48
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
  max_root_drift_m: 0.6
  root_assist: {scale: 0.2, from_iteration: 12000, until_iteration: 16000}
motions:
  - name: walk1_subject1
    motion: data:g1_lafan1_csv/walk1_subject1.csv
    fps: 30
    start_s: 0
    end_s: 12
    scene: flat
