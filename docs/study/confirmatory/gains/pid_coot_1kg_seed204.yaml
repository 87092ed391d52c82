# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 204
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 0.00010794542803781706
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=204 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed204 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 204, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 0.00010794542803781706, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=204 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed204 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 1722.537617854069
        i: 0.037367087866178005
        d: 56.91982355637444
        i_clamp: 1000000.0
      joint2:
        p: 18979.297728390156
        i: 77.70040161042894
        d: 508.5159069347473
        i_clamp: 0.0
      joint3:
        p: 101137.60776011687
        i: 505.40898025842193
        d: 858.6563629665485
        i_clamp: 580459.0749346833
