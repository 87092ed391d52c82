# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 1
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2', 'train_ic1_loop', 'train_ic2_loop']
#   training_cost: 4.033219287674636e-05
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/realtime/pid -p record:=false -p scenarios_file:=ros2_ws/src/cooa_tuner/cooa_tuner/config/realtime_scenarios.yaml -p "scenarios:=[train_ic1,train_ic2,train_ic1_loop,train_ic2_loop]"
#   realtime_default: True
#   why: the study's median seed (docs/study/gains/pid_seed3.yaml) has no delay margin and trips the plant's safety limit in a realtime loop (README: The realtime loop)
#   study_median_seed: docs/study/gains/pid_seed3.yaml
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 1, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2", "train_ic1_loop", "train_ic2_loop"], "training_cost": 4.033219287674636e-05, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/realtime/pid -p record:=false -p scenarios_file:=ros2_ws/src/cooa_tuner/cooa_tuner/config/realtime_scenarios.yaml -p \"scenarios:=[train_ic1,train_ic2,train_ic1_loop,train_ic2_loop]\"", "realtime_default": true, "why": "the study's median seed (docs/study/gains/pid_seed3.yaml) has no delay margin and trips the plant's safety limit in a realtime loop (README: The realtime loop)", "study_median_seed": "docs/study/gains/pid_seed3.yaml"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 3904.634016040652
        i: 2.786182073795841
        d: 78.3882708222335
        i_clamp: 533967.1948102439
      joint2:
        p: 4317.336621690302
        i: 2.137191708103879
        d: 111.18834516633727
        i_clamp: 483553.2136413349
      joint3:
        p: 18284.61498498983
        i: 149.8504711407886
        d: 133.19851684546805
        i_clamp: 608521.9608067488
