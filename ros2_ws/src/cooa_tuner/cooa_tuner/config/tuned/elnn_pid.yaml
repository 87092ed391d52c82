# Gains of controller 'elnn_pid' (eqs. 113-122): Elman neural network like PID (context layers with self-feedback).
# 48 parameters per joint, 144 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: elnn_pid
#   seed: 1
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 1.5855435258135154e-05
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=elnn_pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/elnn_pid
#   tuning_wall_s: 287.6
#   tuning_wall_time: 4 min 48 s
#   study_wall_s: 1164.8
#   study_wall_time: 19 min 25 s
#   study: runs/reproduce
#   reproduced_by: make reproduce (tools/reproduce.py)
# header: {"tuned_by": "cooa_tuner tune", "controller": "elnn_pid", "seed": 1, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 1.5855435258135154e-05, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=elnn_pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/elnn_pid", "tuning_wall_s": 287.6, "tuning_wall_time": "4 min 48 s", "study_wall_s": 1164.8, "study_wall_time": "19 min 25 s", "study": "runs/reproduce", "reproduced_by": "make reproduce (tools/reproduce.py)"}
/**:
  ros__parameters:
    controller: elnn_pid
    derivative_start: zero
    gains:
      joint1:
        kp: 20.0
        ki: 0.0
        kd: 0.8926351741448166
        v11: 1.0
        v12: 1.0
        v13: 0.6938733192865243
        v21: 1.0
        v22: 1.0
        v23: 0.297304197282933
        v31: 1.0
        v32: 1.0
        v33: 0.36193485259087527
        vc11: -0.008032406222035098
        vc12: -0.02998160565021356
        vc13: 0.011534626927975748
        vc21: 0.03
        vc22: 0.03
        vc23: 0.03
        vc31: 0.03
        vc32: 0.03
        vc33: 0.03
        p1: 0.9
        p2: 0.0
        p3: 0.831957199901871
        vv11: 0.0
        vv12: 3.6129304843430576
        vv13: 0.0
        vv21: 0.0
        vv22: 10.0
        vv23: 9.439457922237784
        vv31: 9.573719908602
        vv32: 10.0
        vv33: 4.185548645624117
        vvc11: -0.03
        vvc12: -0.012012374331324925
        vvc13: 0.03
        vvc21: -0.03
        vvc22: 0.03
        vvc23: 0.03
        vvc31: 0.007663684534996102
        vvc32: 0.007634955618357455
        vvc33: 0.002795309439440971
        pp1: 0.9
        pp2: 0.0
        pp3: 0.9
        w1: 10.0
        w2: 10.0
        w3: 4.60917329418647
      joint2:
        kp: 20.0
        ki: 0.0
        kd: 0.8385083984645205
        v11: 1.0
        v12: 0.0
        v13: 0.4011204091235434
        v21: 0.6661082744272672
        v22: 1.0
        v23: 0.0
        v31: 1.0
        v32: 0.0
        v33: 0.5613361299309731
        vc11: 0.03
        vc12: -0.027680220677178215
        vc13: 0.03
        vc21: 0.03
        vc22: 0.03
        vc23: 0.03
        vc31: -0.03
        vc32: 0.02055318132414147
        vc33: -0.03
        p1: 0.9
        p2: 0.8261790793773992
        p3: 0.9
        vv11: 10.0
        vv12: 8.685371668090664
        vv13: 10.0
        vv21: 10.0
        vv22: 10.0
        vv23: 10.0
        vv31: 9.99688929396334
        vv32: 10.0
        vv33: 3.220976685691386
        vvc11: -0.03
        vvc12: 0.03
        vvc13: -0.029942859587583557
        vvc21: -0.03
        vvc22: -0.03
        vvc23: 0.03
        vvc31: -0.03
        vvc32: -0.03
        vvc33: 0.03
        pp1: 0.0
        pp2: 0.0
        pp3: 0.0
        w1: 10.0
        w2: 10.0
        w3: 10.0
      joint3:
        kp: 20.0
        ki: 0.0
        kd: 0.4952758690373028
        v11: 1.0
        v12: 1.0
        v13: 0.3635943383510738
        v21: 1.0
        v22: 0.006460767570610025
        v23: 0.7895316068897199
        v31: 1.0
        v32: 1.0
        v33: 0.42015381394998647
        vc11: 0.03
        vc12: 0.03
        vc13: 0.03
        vc21: 0.03
        vc22: 0.03
        vc23: -0.03
        vc31: 0.0290560966516071
        vc32: 0.03
        vc33: 0.024827047123834715
        p1: 0.40746914312841526
        p2: 0.8484843210672451
        p3: 0.9
        vv11: 10.0
        vv12: 0.0
        vv13: 10.0
        vv21: 10.0
        vv22: 10.0
        vv23: 10.0
        vv31: 10.0
        vv32: 10.0
        vv33: 10.0
        vvc11: -0.03
        vvc12: -0.03
        vvc13: 0.03
        vvc21: -0.03
        vvc22: 0.03
        vvc23: 0.03
        vvc31: -0.01309544453181894
        vvc32: 0.029269451511736794
        vvc33: 0.03
        pp1: 0.9
        pp2: 0.12031585674805609
        pp3: 0.9
        w1: 10.0
        w2: 10.0
        w3: 10.0
