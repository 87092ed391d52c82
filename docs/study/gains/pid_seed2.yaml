# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: pid
#   seed: 2
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.776324957105564e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=2 -p output_dir:=runs/reproduce/tune/pid_seed2 -p record:=false
#   study: docs/study
#   study_seeds: [1, 2, 3, 4, 5]
#   reproduced_by: ros2 run cooa_study reproduce
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 2, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.776324957105564e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=2 -p output_dir:=runs/reproduce/tune/pid_seed2 -p record:=false", "study": "docs/study", "study_seeds": [1, 2, 3, 4, 5], "reproduced_by": "ros2 run cooa_study reproduce"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12588.848479645947
        i: 1.4261028996573675
        d: 144.73670714523954
        i_clamp: 201052.75351317
      joint2:
        p: 19374.720085429584
        i: 0.26068624403272755
        d: 376.9549665110465
        i_clamp: 223147.0939493038
      joint3:
        p: 194785.72011304137
        i: 209.00159812904045
        d: 612.0033470315007
        i_clamp: 720398.847888879
