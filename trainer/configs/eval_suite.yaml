# The sim-to-sim evaluation suite (`scenebot eval --policy P --suite trainer/configs/eval_suite.yaml`),
# the paper's four categories. Where each sequence comes from:
#   free     Unitree's G1 retargets of LAFAN1 walks, runs and dances (shared data, g1_lafan1_csv):
#            walk1_subject1 0-12 s is a training clip of the walking recipes, the other nine are
#            clips or stretches no recipe trains on
#   terrain  the three holosoma climbing captures (shared data, human joint positions at 120 Hz):
#            retargeted to the G1 here, their boxes rebuilt by the hindsight scene reconstruction;
#            seq 1 whole, seq 0's first 7 s (onto its low boxes: its later stretches fail
#            `scenebot check`), seq 2 whole (onto a 0.36 m box, then a 0.72 m one, and down). The
#            climbing expert (climb.yaml) trains on seq 2 and seq 0's excerpt: only seq 1 is unseen
#   object   the OMOMO large-box carry (shared data, holosoma's G1 retarget) and its left/right
#            mirror: the box rebuilt from the hands by the reconstruction (not the true box)
#   sit      generated here (the shared data has no sitting clip): a G1 sitting down on a seat and
#            standing up, feet planted; the seat rebuilt by the reconstruction
# Everything is rebuilt into the evaluation's output folder (scenes/<name>/) at every run.
env:
  fall_height_error_m: 0.25
sequences:
  - {category: free, motion: "data:g1_lafan1_csv/walk1_subject1.csv", fps: 30, start_s: 0, end_s: 12}
  # (the LAFAN1 takes open with a T-pose calibration: these excerpts start after it, mid-walk)
  - {category: free, motion: "data:g1_lafan1_csv/walk1_subject2.csv", fps: 30, start_s: 16, end_s: 26}
  - {category: free, motion: "data:g1_lafan1_csv/walk2_subject3.csv", fps: 30, start_s: 4, end_s: 14}
  # clips no training recipe uses (trainer/configs/walk_many.yaml trains on other takes and
  # other stretches of these subjects): walks, runs and dances of subjects 1-4
  - {category: free, motion: "data:g1_lafan1_csv/walk2_subject4.csv", fps: 30, start_s: 20, end_s: 30}
  - {category: free, motion: "data:g1_lafan1_csv/walk3_subject1.csv", fps: 30, start_s: 5, end_s: 15}
  - {category: free, motion: "data:g1_lafan1_csv/walk3_subject4.csv", fps: 30, start_s: 5, end_s: 15}
  - {category: free, motion: "data:g1_lafan1_csv/run1_subject2.csv", fps: 30, start_s: 10, end_s: 20}
  - {category: free, motion: "data:g1_lafan1_csv/run2_subject4.csv", fps: 30, start_s: 10, end_s: 20}
  - {category: free, motion: "data:g1_lafan1_csv/dance1_subject2.csv", fps: 30, start_s: 10, end_s: 20}
  - {category: free, motion: "data:g1_lafan1_csv/dance2_subject4.csv", fps: 30, start_s: 10, end_s: 20}
  - category: terrain
    name: climb_seq_1
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"
    fps: 120
  - category: terrain
    name: climb_seq_0_start
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 7
  - category: terrain
    name: climb_seq_2
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
  # each climb's first step-up on its own (the issue's per-box excerpts): seq 0 onto its 0.36 m
  # box at 2-3.4 s, seq 2 onto its 0.33 m box at 1.8-2.4 s (0.8 m forward), then standing on it; both are
  # stretches of the climbing expert's training clips (seq 1 is the unseen climb)
  - category: terrain
    name: climb_seq_0_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_0/mocap_climb_seq_0_joint_positions_f900-3700.npy"
    fps: 120
    end_s: 5
  - category: terrain
    name: climb_seq_2_step
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_2/mocap_climb_seq_2_joint_positions_f100-3110.npy"
    fps: 120
    end_s: 5
  - category: object
    name: largebox_003
    reconstruct: true
    mirror: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
  - {category: sit, name: sit_0.38, generate: sit, seat_height_m: 0.38}
  - {category: sit, name: sit_0.33, generate: sit, seat_height_m: 0.33}
