# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 110
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 795
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770569555175012e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=110 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed110 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 110, "population": 100, "iterations": 500, "budget": 50000, "iteration": 795, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770569555175012e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=110 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed110 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.720407139721
        i: 0.005561347560483975
        d: 144.26311588508818
        i_clamp: 408246.99775371526
      joint2:
        p: 19770.3415029937
        i: 0.001635306729999549
        d: 376.47416477819695
        i_clamp: 622084.651155968
      joint3:
        p: 197780.88812607934
        i: 8.929937900229472
        d: 612.9643331741884
        i_clamp: 743789.5325144349
