# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (cmaes)
#   controller: pid
#   seed: 107
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 847
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.77056851929163e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=107 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed107 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (cmaes)", "controller": "pid", "seed": 107, "population": 100, "iterations": 500, "budget": 50000, "iteration": 847, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.77056851929163e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=107 -p output_dir:=/work/confirm/runs/confirm/tune/pid_cmaes_seed107 -p optimizer:=cmaes -p max_evaluations:=50000 -p cma_popsize:=32 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12532.706123917707
        i: 0.06128178776823603
        d: 144.26299426885723
        i_clamp: 292316.756986683
      joint2:
        p: 19770.35494705213
        i: 0.8854901357865925
        d: 376.4741216441345
        i_clamp: 734928.7846107882
      joint3:
        p: 197780.82783112532
        i: 2.5779221527064595
        d: 612.9646932517859
        i_clamp: 607166.6285869483
