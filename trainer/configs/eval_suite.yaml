# The sim-to-sim evaluation suite (`scenebot eval --policy P --suite trainer/configs/eval_suite.yaml`),
# the paper's four categories. Where each sequence comes from:
#   free     Unitree's G1 retargets of LAFAN1 walks (shared data, g1_lafan1_csv): walk1_subject1 is
#            the walking policy's training clip, the other two are subjects/clips it never saw
#   terrain  the holosoma climbing capture (shared data, human joint positions at 120 Hz): retargeted
#            to the G1 here, its boxes rebuilt by the hindsight scene reconstruction
#   object   the OMOMO large-box carry (shared data, holosoma's G1 retarget): the box rebuilt from the
#            hands by the reconstruction (not the true box)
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
  - category: terrain
    name: climb_seq_1
    reconstruct: true
    motion: "data:holosoma/climb/mocap_climb_seq_1/mocap_climb_seq_1_joint_positions_f0-2422.npy"
    fps: 120
  - category: object
    name: largebox_003
    reconstruct: true
    motion: "data:holosoma/g1_wbt_npz/sub3_largebox_003_mj_w_obj.npz"
  - {category: sit, name: sit_0.38, generate: sit, seat_height_m: 0.38}
  - {category: sit, name: sit_0.33, generate: sit, seat_height_m: 0.33}
