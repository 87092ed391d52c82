# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: pid
#   seed: 3
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.772571421774382e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=3 -p output_dir:=runs/reproduce/tune/pid_seed3 -p record:=false
#   study: docs/study
#   study_seeds: [1, 2, 3, 4, 5]
#   reproduced_by: ros2 run cooa_study reproduce
# header: {"tuned_by": "cooa_tuner tune", "controller": "pid", "seed": 3, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.772571421774382e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=3 -p output_dir:=runs/reproduce/tune/pid_seed3 -p record:=false", "study": "docs/study", "study_seeds": [1, 2, 3, 4, 5], "reproduced_by": "ros2 run cooa_study reproduce"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12559.159657824583
        i: 0.0012590739531111019
        d: 144.8188645178223
        i_clamp: 306698.21034399903
      joint2:
        p: 19844.39605444716
        i: 1.2237034724596196
        d: 376.3898696011352
        i_clamp: 741763.4738088896
      joint3:
        p: 197674.96648858293
        i: 4.019517939753996
        d: 612.2645363481308
        i_clamp: 396238.4612402949
