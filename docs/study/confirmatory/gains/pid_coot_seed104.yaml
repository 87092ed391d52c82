# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 104
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.773983877386876e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=104 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed104 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 104, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.773983877386876e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=104 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed104 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12497.608989650076
        i: 4.477037008472243
        d: 144.02878294789977
        i_clamp: 198207.65407091516
      joint2:
        p: 19611.184438337208
        i: 14.168191903121524
        d: 375.4242294174286
        i_clamp: 719087.4821400932
      joint3:
        p: 196288.41465562882
        i: 18.128293415539808
        d: 611.3566521439949
        i_clamp: 580480.4419281102
