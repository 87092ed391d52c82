# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: pid
#   seed: 1
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.778080633603209e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/pid_seed1 -p record:=false
#   study: docs/study
#   study_seeds: [1, 2, 3, 4, 5]
#   reproduced_by: ros2 run cooa_study reproduce
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 1, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.778080633603209e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/pid_seed1 -p record:=false", "study": "docs/study", "study_seeds": [1, 2, 3, 4, 5], "reproduced_by": "ros2 run cooa_study reproduce"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12402.94764331702
        i: 21.903053604665566
        d: 143.412623192049
        i_clamp: 983338.445807831
      joint2:
        p: 19741.62557462792
        i: 0.09918108202862623
        d: 374.7039105039246
        i_clamp: 393088.210479194
      joint3:
        p: 195027.5306431571
        i: 0.001
        d: 614.6173969552805
        i_clamp: 281338.43337773194
