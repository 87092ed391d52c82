# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: pid
#   seed: 5
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.767179535710214e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=5 -p output_dir:=runs/reproduce/tune/pid_seed5 -p record:=false
#   study: docs/study
#   study_seeds: [1, 2, 3, 4, 5]
#   reproduced_by: ros2 run cooa_study reproduce
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 5, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.767179535710214e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=5 -p output_dir:=runs/reproduce/tune/pid_seed5 -p record:=false", "study": "docs/study", "study_seeds": [1, 2, 3, 4, 5], "reproduced_by": "ros2 run cooa_study reproduce"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12485.355035775023
        i: 0.001011168337804652
        d: 142.8957120742859
        i_clamp: 392818.34788018715
      joint2:
        p: 19804.314430656723
        i: 1243991.0386766572
        d: 372.9299610387168
        i_clamp: 10.801006596440496
      joint3:
        p: 195763.8461845657
        i: 6.786562816159706
        d: 609.5018024100616
        i_clamp: 770149.4797601575
