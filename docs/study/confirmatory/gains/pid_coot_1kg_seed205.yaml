# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 205
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 0.00010788361064838975
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=205 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed205 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 205, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 0.00010788361064838975, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=205 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed205 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 1825.9565986169514
        i: 0.03074042557250366
        d: 59.851833212465564
        i_clamp: 978515.6208475273
      joint2:
        p: 20062.434296516294
        i: 1.6022197009955474
        d: 528.4723262162735
        i_clamp: 225091.07016867973
      joint3:
        p: 105812.08980431725
        i: 0.03137662364327624
        d: 880.3780882293044
        i_clamp: 851799.5234850252
