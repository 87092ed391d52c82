# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 406
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0007567757042854176
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=406 -p output_dir:=runs/robust/tune/nn_pid_robust_seed406 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 406, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0007567757042854176, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=406 -p output_dir:=runs/robust/tune/nn_pid_robust_seed406 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 5864.237989388994
        ki: 15973.637765129324
        kd: 132.34470119759337
        n: 1453.5983588841218
        v11: 0.06204723716019024
        v12: 0.2611730108963838
        v13: 0.32105839110683543
        v21: -0.505302219047621
        v22: -0.5858155022734857
        v23: 0.510137079373832
        v31: 0.28336436898035655
        v32: 0.5325760159873335
        v33: 0.9997426582542008
        vv11: -0.7192976492266214
        vv12: -0.11534419561336835
        vv13: 0.051680122030903754
        vv21: -0.24322513330945933
        vv22: -0.3456669454462633
        vv23: -0.10718064075028137
        vv31: -0.23372272162670849
        vv32: -0.3776207026654402
        vv33: -0.1406475489264141
        w11: 0.00024268187109955855
        w12: -0.00037159478988402006
        w13: 0.00042319450097765156
        w21: -0.0019140049778783724
        w22: 0.003180357481500214
        w23: 0.002568103695483319
        w31: 0.0028042173282366413
        w32: 0.0017368080406981806
        w33: -0.0058234501920978845
      joint2:
        kp: 37597.876360494105
        ki: 0.001162267287958514
        kd: 316.24357225318926
        n: 4118.217148349525
        v11: -0.06273172580802741
        v12: 0.856132586839968
        v13: 0.8345890054340811
        v21: -0.7121459425617145
        v22: 0.1370105717986003
        v23: 0.024394335691099743
        v31: 0.1381251147653298
        v32: 0.17562071101001278
        v33: 0.24707252910068517
        vv11: -0.26275422589495906
        vv12: -0.019932616802544992
        vv13: 0.2628354201651482
        vv21: 0.09606952924133161
        vv22: 0.34882892410651517
        vv23: 0.9204458266751109
        vv31: 0.026794418923077344
        vv32: 0.18356507340989764
        vv33: -0.8720459631483921
        w11: -0.0019150062897379618
        w12: 0.0017487961557553393
        w13: 0.0037060726222255666
        w21: 0.002131458469483277
        w22: -0.007490127787925685
        w23: -0.0012941956837093905
        w31: -0.0011988026550069448
        w32: 0.0020953149058243977
        w33: 0.0010374728460918127
      joint3:
        kp: 50152.85175955136
        ki: 2202.244380915155
        kd: 371.3468997251485
        n: 7726.779153001978
        v11: -0.9715235578478693
        v12: 0.2934237573317441
        v13: -0.06827674201782685
        v21: 0.6955461772942388
        v22: -0.015678493838753096
        v23: -0.04693326211606687
        v31: 0.1642237235764404
        v32: 0.028234443845523767
        v33: 0.12833958753460545
        vv11: 0.05020851838554382
        vv12: -0.4712208723015361
        vv13: 0.9680333678827293
        vv21: 0.5912419004592491
        vv22: 0.1550177843725864
        vv23: 0.12993175738346044
        vv31: 0.05833094663176389
        vv32: -0.03349556085009525
        vv33: -0.6335092820430458
        w11: 0.001207892718414913
        w12: -0.002249668378749594
        w13: 0.003125245242796003
        w21: -0.0018363811754375475
        w22: 0.0007129290357828504
        w23: 0.006408836110866318
        w31: 0.0012692477865572987
        w32: 0.0013834783236868872
        w33: -0.0011559709302889083
