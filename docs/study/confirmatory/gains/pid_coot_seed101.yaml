# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 101
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.790315295686711e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=101 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed101 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 101, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.790315295686711e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=101 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed101 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12221.057141150557
        i: 1.8186154290756773
        d: 137.15074462632487
        i_clamp: 497066.8031024758
      joint2:
        p: 19520.12818715067
        i: 3.738597787326401
        d: 368.35816481428395
        i_clamp: 173700.93848783104
      joint3:
        p: 195031.23617155082
        i: 1.7023122961506856
        d: 609.865290989176
        i_clamp: 408669.3190670238
