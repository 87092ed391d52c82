# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 105
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.778313809152875e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=105 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed105 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 105, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.778313809152875e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=105 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed105 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12609.13957036332
        i: 33.06652015144879
        d: 145.6752369685663
        i_clamp: 0.0
      joint2:
        p: 19601.62709073356
        i: 11.334607241106864
        d: 378.0026336516394
        i_clamp: 403.4828718353952
      joint3:
        p: 198169.76021762294
        i: 1051.1701433929875
        d: 613.7114409323517
        i_clamp: 384719.88070500206
