# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 407
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0008717377054214378
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=407 -p output_dir:=runs/robust/tune/nn_pid_robust_seed407 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 407, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0008717377054214378, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=407 -p output_dir:=runs/robust/tune/nn_pid_robust_seed407 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 3459.52325552905
        ki: 3.6302841611720615
        kd: 117.87180412986459
        n: 377.10158812172483
        v11: -0.4933940579922663
        v12: 0.17109205060439447
        v13: 0.25048283974551355
        v21: 0.19361049499338942
        v22: -0.06578799509749975
        v23: -0.9252638623195045
        v31: -0.6818555592615115
        v32: -0.43061366592242273
        v33: -0.1899884041572176
        vv11: 0.17911689002899778
        vv12: -0.01206180627405998
        vv13: 0.9343477745005246
        vv21: -0.2758103917064132
        vv22: -0.320957467298121
        vv23: -0.7563877729068156
        vv31: -0.08796790551419006
        vv32: 0.16124352816744675
        vv33: 0.018036246241951832
        w11: -0.00106717021313468
        w12: 0.003158492552240478
        w13: 0.004631058025068311
        w21: -0.002411717120094486
        w22: 0.0001650022128282292
        w23: 0.0030502849779172818
        w31: -0.0011697799031360917
        w32: 0.006441894734545382
        w33: -0.002340250184623436
      joint2:
        kp: 15075.61260060848
        ki: 13990.43709175084
        kd: 314.0469478448583
        n: 466.341334510218
        v11: 0.18639559686484125
        v12: -0.2568815205275904
        v13: -0.5798717919162361
        v21: 0.20317646845010384
        v22: 0.477418008818555
        v23: 0.16323109326789334
        v31: -0.06337854359333994
        v32: -0.08160285208689794
        v33: -0.16555033961564342
        vv11: 0.0067417081464633
        vv12: -0.650153865549667
        vv13: 0.37133084593311594
        vv21: 0.2567739164699923
        vv22: 0.24407387592830562
        vv23: 0.14849942350769976
        vv31: -0.12294724361084991
        vv32: 0.008784113820646677
        vv33: -0.06048109215175867
        w11: -0.0011933413761692703
        w12: 0.00379256753972905
        w13: 0.0007538409777721664
        w21: 0.00161989862898352
        w22: -0.0038379933698111704
        w23: -0.003648339662857849
        w31: 0.0012373998647661323
        w32: -0.007981460710673132
        w33: 0.009945551818085593
      joint3:
        kp: 50052.82570192845
        ki: 10749.577604446516
        kd: 375.25998956883666
        n: 8508.868895277425
        v11: 0.06292538297743105
        v12: -0.6660307689989022
        v13: -0.14865832541362684
        v21: 0.3721453540224889
        v22: -0.21716665063343135
        v23: 0.23396567596832274
        v31: 0.43161105894226975
        v32: -0.30397666511953797
        v33: 0.8557407161078395
        vv11: 0.2538410737456728
        vv12: 0.2753093514034257
        vv13: 0.8993975840463482
        vv21: 0.003810675398632949
        vv22: 0.06293619640068829
        vv23: -0.41717266318348567
        vv31: -0.1303595978021527
        vv32: 0.09715651361238548
        vv33: 0.5130713623846404
        w11: -0.0010612882602083057
        w12: 0.0005109078649260454
        w13: 0.0016381916959400302
        w21: -0.003954402444062737
        w22: 0.001363804849955346
        w23: 0.0033281604008834112
        w31: 0.006047420507260255
        w32: 0.0012717636430222945
        w33: -0.002915019382067851
