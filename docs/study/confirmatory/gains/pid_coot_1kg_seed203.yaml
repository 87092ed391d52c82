# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 203
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 0.0001078560218337601
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=203 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed203 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 203, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 0.0001078560218337601, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=203 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed203 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 1801.461970843689
        i: 0.41034161264604646
        d: 59.199331562080474
        i_clamp: 0.0
      joint2:
        p: 19998.391972160112
        i: 0.010256450155071964
        d: 525.1309632595202
        i_clamp: 485995.07772218954
      joint3:
        p: 107003.08892129421
        i: 5.713140757989839
        d: 875.377136205566
        i_clamp: 604044.3199429233
