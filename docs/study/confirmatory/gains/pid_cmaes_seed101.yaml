# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 101
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 786
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770568655396478e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=101 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed101 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 101, "population": 100, "iterations": 500, "budget": 50000, "iteration": 786, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770568655396478e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=101 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed101 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.712847492985
        i: 0.005859030958582733
        d: 144.2630912042439
        i_clamp: 168848.46951884104
      joint2:
        p: 19770.352920007612
        i: 1.4460494833006348
        d: 376.47414238927
        i_clamp: 188.18981035671635
      joint3:
        p: 197780.6436937958
        i: 0.016754087122304
        d: 612.9646483999466
        i_clamp: 839214.7648151292
