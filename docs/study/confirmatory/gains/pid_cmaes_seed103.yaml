# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 103
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 813
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770569506318575e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=103 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed103 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 103, "population": 100, "iterations": 500, "budget": 50000, "iteration": 813, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770569506318575e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=103 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed103 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.71446546731
        i: 0.03733531843772861
        d: 144.26307683367355
        i_clamp: 347394.3830499628
      joint2:
        p: 19770.358202293093
        i: 0.009450083118290025
        d: 376.4740746761921
        i_clamp: 272016.41014956066
      joint3:
        p: 197780.8034786901
        i: 9.313305781709841
        d: 612.9644414142631
        i_clamp: 746029.513703954
