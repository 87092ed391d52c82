# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 201
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 0.00010790953519847058
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=201 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed201 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 201, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 0.00010790953519847058, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=201 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_1kg_seed201 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 1751.1269511197527
        i: 0.056695330793559054
        d: 57.73093402392558
        i_clamp: 215778.80464847272
      joint2:
        p: 20322.82654658681
        i: 0.0012056404063562859
        d: 528.2669431370283
        i_clamp: 821822.9068465589
      joint3:
        p: 106553.28035981781
        i: 32.266819230868734
        d: 884.2028245023577
        i_clamp: 36033.48967227781
