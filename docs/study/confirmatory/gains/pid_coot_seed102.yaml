# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 102
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.772505131989128e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=102 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed102 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 102, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.772505131989128e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=102 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed102 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12552.005784815387
        i: 0.08525623055506557
        d: 144.41256780010423
        i_clamp: 986127.2364325692
      joint2:
        p: 19649.965292751123
        i: 1.9199250659774263
        d: 376.8502700160243
        i_clamp: 1000000.0
      joint3:
        p: 195944.60426012008
        i: 732.9456721145854
        d: 613.7719805590796
        i_clamp: 261625.33045807146
