# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 107
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.772710994250014e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=107 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed107 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 107, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.772710994250014e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=107 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed107 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12536.226317117302
        i: 3.4699018404480473
        d: 144.35104415701107
        i_clamp: 576288.2819179961
      joint2:
        p: 19906.28227928779
        i: 0.5740798100711756
        d: 375.2511152410003
        i_clamp: 222213.5484818566
      joint3:
        p: 197477.39530542836
        i: 0.0021788934343966197
        d: 611.3353559729649
        i_clamp: 885746.215854165
