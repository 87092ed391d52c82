# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: pid
#   seed: 109
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 9.790771609024152e-06
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=109 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed109 -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "pid", "seed": 109, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 9.790771609024152e-06, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=pid -p population:=100 -p iterations:=500 -p seed:=109 -p output_dir:=/work/confirm/runs/confirm/tune/pid_coot_seed109 -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 12194.155709241797
        i: 0.051223909235840206
        d: 136.1686678625468
        i_clamp: 864418.2633872913
      joint2:
        p: 19376.45861162045
        i: 0.003175163642840123
        d: 368.8981229276779
        i_clamp: 25664.775122277522
      joint3:
        p: 195215.34283536783
        i: 6.451059336653561
        d: 611.2537926307161
        i_clamp: 756396.3228455224
