# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 110
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.812672553869105e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=110 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed110 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 110, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.812672553869105e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=110 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed110 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 11554.633533747734
        i: 15.102657566055267
        d: 137.69023744040794
        i_clamp: 717579.1734075793
      joint2:
        p: 21619.603333142204
        i: 80.79076526286565
        d: 361.5517778889955
        i_clamp: 421522.1058916021
      joint3:
        p: 175393.14820477512
        i: 0.6545235028306345
        d: 601.8168751790254
        i_clamp: 341581.59944728564
