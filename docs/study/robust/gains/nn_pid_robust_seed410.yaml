# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 410
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0008409388955520709
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=410 -p output_dir:=runs/robust/tune/nn_pid_robust_seed410 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 410, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0008409388955520709, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=410 -p output_dir:=runs/robust/tune/nn_pid_robust_seed410 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 4194.713285943427
        ki: 130.60900128297595
        kd: 113.20689042184529
        n: 708.3782350445639
        v11: -0.6906195950953619
        v12: 0.04660545139388012
        v13: 0.28484513203904843
        v21: -0.2622318242045347
        v22: 0.0007927645552968424
        v23: -0.6968003971701059
        v31: -0.3234425112952651
        v32: 0.0332440860018046
        v33: -0.15815102694153407
        vv11: -0.19035040735448294
        vv12: -0.6387132563065548
        vv13: -0.03784565166737534
        vv21: 0.39430602743685017
        vv22: -0.03202464050724785
        vv23: 0.14721855325622954
        vv31: -0.009486578274068243
        vv32: -0.4761315361844494
        vv33: 0.8243804387664198
        w11: -0.0037648634371353095
        w12: -0.0027824256231542793
        w13: -0.0012181343666005263
        w21: 0.004759327084608249
        w22: -0.004213675222409258
        w23: 0.004884778695453729
        w31: -0.007099936070965013
        w32: 0.007887575424829294
        w33: 0.005676323706848177
      joint2:
        kp: 20546.889635588355
        ki: 33916.975134015294
        kd: 276.4289552332041
        n: 677.75192262423
        v11: 0.04240226056755982
        v12: 0.21527155893708777
        v13: 0.6681413735923635
        v21: 0.07467091096675567
        v22: 0.48373879358904753
        v23: 0.1950888792675031
        v31: -0.003188819654925753
        v32: -0.2981921099151978
        v33: 0.43177324145610846
        vv11: -0.0005288262392518862
        vv12: -0.2192565136879041
        vv13: -0.4837848812152003
        vv21: 0.19908860795407812
        vv22: -0.5902138870806264
        vv23: -0.037065527828849115
        vv31: 0.15542671838156114
        vv32: -0.7662116847139673
        vv33: -0.3275510822021517
        w11: -3.7852799615989486e-05
        w12: 0.0010473435503659389
        w13: -0.007738220158576185
        w21: 0.002210195935282479
        w22: 0.0007703272652548434
        w23: 0.001965837978135588
        w31: -0.004832497437500456
        w32: -0.001181334808191521
        w33: -0.0011198001494702916
      joint3:
        kp: 51284.99794416161
        ki: 12.919448449995166
        kd: 357.769400136109
        n: 4823.460246881028
        v11: -0.09298801548672189
        v12: 0.3656115238164683
        v13: 0.2670285536135124
        v21: 0.14324274511347762
        v22: -0.2578317967796165
        v23: 0.2773646204884115
        v31: 0.4126082856993082
        v32: 0.0458428566367971
        v33: 0.013482707839659202
        vv11: 0.370538849709633
        vv12: 0.05279121783486922
        vv13: 0.17031484075951117
        vv21: -0.0008580547031085854
        vv22: 0.6080758724105887
        vv23: -0.5540673669026813
        vv31: 0.06542186042810655
        vv32: 0.18809404128508866
        vv33: -0.8235083256396941
        w11: 0.0013149206960404467
        w12: -0.0008903844800602708
        w13: 0.002065982674328892
        w21: -0.0017535776799631466
        w22: 0.0022612658719773047
        w23: -0.003768246393839877
        w31: -0.0049591445556866984
        w32: 0.0035502882381249217
        w33: 0.00822567080036001
