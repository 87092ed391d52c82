# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 408
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0007469181600566606
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=408 -p output_dir:=runs/robust/tune/pid_robust_seed408 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 408, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0007469181600566606, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=408 -p output_dir:=runs/robust/tune/pid_robust_seed408 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 6103.969453303251
        i: 2.711601038861873
        d: 147.83879774541944
        i_clamp: 419116.02800858533
      joint2:
        p: 38375.70575325486
        i: 0.1658319419659568
        d: 323.9555098912281
        i_clamp: 883456.7575257958
      joint3:
        p: 50340.537680489375
        i: 88.37315703589753
        d: 371.7988054891807
        i_clamp: 123091.5909309288
