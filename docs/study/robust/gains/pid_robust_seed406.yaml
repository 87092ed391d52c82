# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 406
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.000747060849159766
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=406 -p output_dir:=runs/robust/tune/pid_robust_seed406 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 406, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.000747060849159766, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=406 -p output_dir:=runs/robust/tune/pid_robust_seed406 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 6129.230944037008
        i: 0.7665491612603884
        d: 147.5717028625092
        i_clamp: 75296.97989836725
      joint2:
        p: 37003.35374089702
        i: 506.77217771847523
        d: 331.29580627857143
        i_clamp: 22531.976064190498
      joint3:
        p: 50377.374901833275
        i: 58.90536018692607
        d: 372.58602547214286
        i_clamp: 557396.8839126113
