# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 104
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 781
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.770569237003037e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=104 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed104 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 104, "population": 100, "iterations": 500, "budget": 50000, "iteration": 781, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.770569237003037e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=104 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed104 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.712575391815
        i: 0.03293629872059496
        d: 144.26307642545126
        i_clamp: 845922.1974230204
      joint2:
        p: 19770.38115389193
        i: 0.0017422036302945287
        d: 376.47404391919036
        i_clamp: 812474.389952956
      joint3:
        p: 197781.0763725392
        i: 3.7413166868549923
        d: 612.9643350816528
        i_clamp: 645133.6529685963
