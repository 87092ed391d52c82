# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: pid
#   seed: 4
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.771715687736532e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=4 -p output_dir:=runs/reproduce/tune/pid_seed4 -p record:=false
#   study: docs/study
#   study_seeds: [1, 2, 3, 4, 5]
#   reproduced_by: ros2 run cooa_study reproduce
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 4, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.771715687736532e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=4 -p output_dir:=runs/reproduce/tune/pid_seed4 -p record:=false", "study": "docs/study", "study_seeds": [1, 2, 3, 4, 5], "reproduced_by": "ros2 run cooa_study reproduce"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12555.826948732845
        i: 6.856893872444491
        d: 144.50366473693347
        i_clamp: 285415.60322291777
      joint2:
        p: 19727.690859716826
        i: 3.3156037789216457
        d: 376.9754937197118
        i_clamp: 906256.3575318317
      joint3:
        p: 196483.7098874227
        i: 15.14537549720869
        d: 614.1416694330843
        i_clamp: 274568.8368136133
