# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 205
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 0.00012105632386011592
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=205 -p output_dir:=/work/confirm/runs/confirm/tune/nn_pid_coot_1kg_seed205 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 205, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 0.00012105632386011592, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=205 -p output_dir:=/work/confirm/runs/confirm/tune/nn_pid_coot_1kg_seed205 -p arm_params_file:=ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 968.4914162751409
        ki: 31.831314530885457
        kd: 35.8223878194885
        n: 770.2033241109922
        v11: 0.1401201239049989
        v12: -0.3729231864031356
        v13: 0.030435494637425373
        v21: -0.30244696546970967
        v22: -0.7824956297133709
        v23: 0.022941213330000074
        v31: 0.03420672044831518
        v32: 0.12449081675288982
        v33: -0.09233971410305501
        vv11: 0.4767908827248068
        vv12: -0.24794512709769842
        vv13: 0.1705260515804716
        vv21: -0.1662428336021063
        vv22: -0.18960600953948395
        vv23: -0.7028622976984003
        vv31: 0.4521426383894971
        vv32: -0.14657069369151152
        vv33: 0.04499463647999448
        w11: -0.0041802497406057525
        w12: 0.001803247829481627
        w13: 0.006110026129620305
        w21: 0.004830131748085014
        w22: 0.0007697132233929155
        w23: -0.003087814823248274
        w31: -0.0016816011062348282
        w32: -0.0016907039318696186
        w33: 0.004655110484783226
      joint2:
        kp: 4287.66088132039
        ki: 1125.5404017489163
        kd: 166.47132601687503
        n: 1094.7927752911687
        v11: 0.08353136805141965
        v12: -0.7885410725800717
        v13: -0.36076958530864306
        v21: 0.89910213232235
        v22: 0.02081946484969585
        v23: -0.19173842551707646
        v31: -0.2484887290365605
        v32: 0.263993791948897
        v33: -0.020545498733350778
        vv11: -0.9875876499936619
        vv12: 0.09608825035139203
        vv13: 0.22285488392197067
        vv21: 0.6073880629918773
        vv22: 0.5750737311400614
        vv23: 0.5144742474607181
        vv31: -0.15045647147249602
        vv32: 0.7711173285476202
        vv33: 0.03335628641595623
        w11: 0.003924668612273889
        w12: -0.0021475386265853414
        w13: -0.005808588306078947
        w21: -0.0012362335404354752
        w22: -0.0004918195715636215
        w23: -0.006803252075213359
        w31: 0.00984710726152719
        w32: 0.0030157009014427465
        w33: -0.00031806432672640907
      joint3:
        kp: 11565.169419884096
        ki: 755.5322271558235
        kd: 127.56969671800964
        n: 1197.8272905989575
        v11: 0.0889057633698923
        v12: -0.3666335893454193
        v13: 0.1975090082040575
        v21: -0.6508260474911786
        v22: -0.3591176018943657
        v23: 0.3021200539241777
        v31: 0.18514605554514654
        v32: -0.1474053234520204
        v33: -0.17459416693635488
        vv11: 0.17192388404937095
        vv12: 0.7853492018666723
        vv13: -0.8308599982762598
        vv21: 0.832270393378543
        vv22: -0.46203490361963284
        vv23: -0.7286397512680252
        vv31: 0.5355739949514439
        vv32: 0.144233446531306
        vv33: 0.1963376043290536
        w11: 0.0027565563596320675
        w12: 0.002804147340945499
        w13: -0.0002079473523963666
        w21: -0.00044184169955661164
        w22: -0.0009038082201812767
        w23: 0.004486331761073086
        w31: 0.006430938888684131
        w32: 0.00438247055227744
        w33: 0.0018859209027947434
