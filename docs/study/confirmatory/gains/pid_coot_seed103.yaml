# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 103
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.807799764464174e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=103 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed103 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 103, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.807799764464174e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=103 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed103 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 11774.198049965871
        i: 3.0258339004775205
        d: 139.18578663067535
        i_clamp: 745748.1197994596
      joint2:
        p: 20485.517358359575
        i: 1.2446081900157744
        d: 361.9531841747011
        i_clamp: 810817.9219626697
      joint3:
        p: 173992.14395581832
        i: 97.80766106966546
        d: 591.5146973814875
        i_clamp: 91580.13502866884
