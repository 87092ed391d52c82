# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 407
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0007610875348389194
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=407 -p output_dir:=runs/robust/tune/pid_robust_seed407 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 407, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0007610875348389194, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=407 -p output_dir:=runs/robust/tune/pid_robust_seed407 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 6280.210691350422
        i: 0.0039061056466912878
        d: 150.09216868411266
        i_clamp: 33611.660633523876
      joint2:
        p: 37677.58666332633
        i: 0.03572994603549365
        d: 314.29664641249786
        i_clamp: 441942.0310566305
      joint3:
        p: 52756.06607553265
        i: 233.1304132034789
        d: 326.23687925553406
        i_clamp: 494649.7021711135
