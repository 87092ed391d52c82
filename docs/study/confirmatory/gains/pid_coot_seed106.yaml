# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 106
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.807596086630774e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=106 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed106 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 106, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.807596086630774e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=106 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed106 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12159.323153685309
        i: 12.30899288264203
        d: 137.05575149147535
        i_clamp: 775487.8424976157
      joint2:
        p: 20202.6072878696
        i: 6.555980459565501
        d: 366.04069266492854
        i_clamp: 563077.5689062881
      joint3:
        p: 193281.56417673294
        i: 11.9715993968265
        d: 598.1388708770621
        i_clamp: 99511.77060102375
