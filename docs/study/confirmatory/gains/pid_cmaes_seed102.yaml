# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 102
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 773
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.7705687549118e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=102 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed102 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 102, "population": 100, "iterations": 500, "budget": 50000, "iteration": 773, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.7705687549118e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=102 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed102 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.70253182524
        i: 0.0579843583251555
        d: 144.2629664596122
        i_clamp: 454043.5378257122
      joint2:
        p: 19770.33523840833
        i: 1.2423619653879765
        d: 376.47407786897327
        i_clamp: 537101.5996206672
      joint3:
        p: 197780.99932192115
        i: 0.004631752089606365
        d: 612.9645334906539
        i_clamp: 867892.2856449939
