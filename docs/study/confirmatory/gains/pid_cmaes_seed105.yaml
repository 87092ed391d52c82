# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 105
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 763
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.77056840562057e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=105 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed105 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 105, "population": 100, "iterations": 500, "budget": 50000, "iteration": 763, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.77056840562057e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=105 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed105 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.7076832785
        i: 0.017425403739415177
        d: 144.2630193111061
        i_clamp: 771317.181082038
      joint2:
        p: 19770.354038204816
        i: 1.2882658334489232
        d: 376.47405581436914
        i_clamp: 746136.9021378976
      joint3:
        p: 197780.97127985946
        i: 0.39068218007990274
        d: 612.9643629271148
        i_clamp: 291675.528637208
