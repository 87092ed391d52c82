# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune
#   controller: nn_pid
#   seed: 1
#   population: 100
#   iterations: 500
#   iteration: 500
#   training_scenarios: ['train_ic1', 'train_ic2']
#   training_cost: 3.293402394863921e-05
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/nn_pid
#   tuning_wall_s: 323.6
#   tuning_wall_time: 5 min 24 s
#   study_wall_s: 1164.8
#   study_wall_time: 19 min 25 s
#   study: runs/reproduce
#   reproduced_by: make reproduce (tools/reproduce.py)
# header: {"tuned_by": "cooa_tuner tune", "controller": "nn_pid", "seed": 1, "population": 100, "iterations": 500, "iteration": 500, "training_scenarios": ["train_ic1", "train_ic2"], "training_cost": 3.293402394863921e-05, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=1 -p output_dir:=runs/reproduce/tune/nn_pid", "tuning_wall_s": 323.6, "tuning_wall_time": "5 min 24 s", "study_wall_s": 1164.8, "study_wall_time": "19 min 25 s", "study": "runs/reproduce", "reproduced_by": "make reproduce (tools/reproduce.py)"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: zero
    gains:
      joint1:
        kp: 1065.0800199703772
        ki: 2443.279394457202
        kd: 57.26276368592603
        n: 80.35934606639172
        v11: -0.3288134249447884
        v12: 0.20652776770744422
        v13: -0.3395319958707865
        v21: -0.8784939001482939
        v22: 0.9992169251881952
        v23: -0.10434301323527828
        v31: -0.5874188391578221
        v32: 0.22138161306503767
        v33: -0.23000659111372718
        vv11: 0.4529691297673512
        vv12: -0.824018957416604
        vv13: 0.7318490557154341
        vv21: -0.5793777971047577
        vv22: 0.10283588493501461
        vv23: 0.2729892197906846
        vv31: -0.6784012021540877
        vv32: -0.8375933866907509
        vv33: -0.6573798146989953
        w11: 0.004304306978397222
        w12: -0.008144132217085492
        w13: 0.0048935871362820104
        w21: -0.009085922725870872
        w22: -0.009996678579801304
        w23: -0.00021652346661991373
        w31: -0.002561632897701988
        w32: 0.004341119171784597
        w33: -0.0006779253564592869
      joint2:
        kp: 2414.1056142626467
        ki: 4987.79562350965
        kd: 73.46223412018213
        n: 999.9040558087413
        v11: 0.6462747030347485
        v12: 0.1298591299068185
        v13: 0.998940646557713
        v21: -0.1520569704635798
        v22: 0.9997572240375365
        v23: 0.6079360689721967
        v31: -0.1911321631752071
        v32: -0.024919218591430425
        v33: -0.4700856818347689
        vv11: 0.6136287811772979
        vv12: -0.10461373282146394
        vv13: -0.9997953520262552
        vv21: -0.06676027405332617
        vv22: -1.0
        vv23: 0.9997589813351924
        vv31: -0.27537679328757375
        vv32: 0.6384689889660105
        vv33: 0.4728990962315089
        w11: -0.002502813272683937
        w12: 0.004002467445441069
        w13: 0.0030684607354258078
        w21: -0.0004603570291322482
        w22: 0.003332544428639297
        w23: 0.004146065274925842
        w31: 0.0022510655701042325
        w32: 0.0002929049051205628
        w33: 0.005236827261697488
      joint3:
        kp: 2500.0
        ki: 1205.8169325964848
        kd: 99.98494166930237
        n: 540.2383872094389
        v11: 0.9002846083836415
        v12: 0.5732639646275017
        v13: 0.426741740089932
        v21: -0.08849487306919374
        v22: 0.24198513549780482
        v23: -0.36133417058965206
        v31: -0.6956584157646652
        v32: -0.9995727072902805
        v33: -0.17414010597853624
        vv11: -0.18943433256186512
        vv12: 0.5534473433453789
        vv13: 1.0
        vv21: -0.5101445623488532
        vv22: -0.15439046418278168
        vv23: -0.37084354512548195
        vv31: -0.06575926121029775
        vv32: 0.050708857471534
        vv33: -0.322474227849179
        w11: 0.006997811726070899
        w12: -0.004511729060366351
        w13: 0.006634476399388564
        w21: -0.0003834682094220472
        w22: 0.0032326431908031397
        w23: -0.0088427042339866
        w31: 0.0026392792536249475
        w32: -0.0026434022832174356
        w33: 0.007580747181488445
