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
#   training_cost: 3.6527561628011144e-05
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/pid
#   tuning_wall_s: 247.7
#   tuning_wall_time: 4 min 08 s
#   study_wall_s: 1164.8
#   study_wall_time: 19 min 25 s
#   study: runs/reproduce
#   reproduced_by: make reproduce (tools/reproduce.py)
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 1, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 3.6527561628011144e-05, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/pid", "tuning_wall_s": 247.7, "tuning_wall_time": "4 min 08 s", "study_wall_s": 1164.8, "study_wall_time": "19 min 25 s", "study": "runs/reproduce", "reproduced_by": "make reproduce (tools/reproduce.py)"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 2499.9971620906113
        i: 4779.709425029193
        d: 60.850591417718114
        i_clamp: 0.25901455355194786
      joint2:
        p: 2499.999985139652
        i: 4999.909051923102
        d: 60.148729314961834
        i_clamp: 0.2720310469910244
      joint3:
        p: 2499.9999888578022
        i: 9.748605071996805e-08
        d: 59.83229825541713
        i_clamp: 94.35102381184137
