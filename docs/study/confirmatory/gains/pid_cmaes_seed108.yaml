# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 108
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 812
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770568920141015e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=108 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed108 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 108, "population": 100, "iterations": 500, "budget": 50000, "iteration": 812, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770568920141015e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=108 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed108 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.714395689944
        i: 0.060247692461341554
        d: 144.26311036961064
        i_clamp: 968065.191999307
      joint2:
        p: 19770.388488087403
        i: 0.880016916665312
        d: 376.47393395408915
        i_clamp: 329081.8575332674
      joint3:
        p: 197781.0729352143
        i: 1.9862209714445949
        d: 612.964066566424
        i_clamp: 383322.4294856897
