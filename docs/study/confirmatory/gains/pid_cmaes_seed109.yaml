# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 109
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 792
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770568559278118e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=109 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed109 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 109, "population": 100, "iterations": 500, "budget": 50000, "iteration": 792, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770568559278118e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=109 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed109 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.698744849295
        i: 0.0018370827493002862
        d: 144.26294924955099
        i_clamp: 14821.577512644519
      joint2:
        p: 19770.353754146974
        i: 1.378954813719366
        d: 376.47398902745334
        i_clamp: 410253.7543160157
      joint3:
        p: 197780.64773774068
        i: 0.0010490109708172096
        d: 612.9647165245366
        i_clamp: 357116.8922472028
