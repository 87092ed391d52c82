# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 108
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.778192914557322e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=108 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed108 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 108, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.778192914557322e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=108 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed108 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12453.236883705955
        i: 0.004162722967719515
        d: 143.7510916595292
        i_clamp: 498370.3891112541
      joint2:
        p: 19707.73118498381
        i: 0.0013544479005229368
        d: 375.88214868699436
        i_clamp: 614637.9868008097
      joint3:
        p: 195568.93818940426
        i: 2374.9059913968795
        d: 615.0348362446657
        i_clamp: 15169.02928662448
