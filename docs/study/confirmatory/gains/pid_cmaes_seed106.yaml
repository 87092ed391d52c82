# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 106
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 784
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.77056851671845e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=106 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed106 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 106, "population": 100, "iterations": 500, "budget": 50000, "iteration": 784, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.77056851671845e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=106 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed106 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.707909488425
        i: 0.0010000003663843155
        d: 144.2630450502438
        i_clamp: 999424.2977155724
      joint2:
        p: 19770.371844525656
        i: 0.9917978757393449
        d: 376.4739445678281
        i_clamp: 138700.75571550394
      joint3:
        p: 197780.89795147907
        i: 0.0010347566651787404
        d: 612.9643211547968
        i_clamp: 50626.47662096337
