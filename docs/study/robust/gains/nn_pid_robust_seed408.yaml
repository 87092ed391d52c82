# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 408
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0009987995377963373
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=408 -p output_dir:=runs/robust/tune/nn_pid_robust_seed408 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 408, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0009987995377963373, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=408 -p output_dir:=runs/robust/tune/nn_pid_robust_seed408 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 1723.1938046553764
        ki: 114.29691183930846
        kd: 54.44124664197016
        n: 544.758549451003
        v11: -0.19215049712461546
        v12: -0.045438482544983276
        v13: -0.205742622666326
        v21: -0.22899458310928214
        v22: 0.16315086651440766
        v23: 0.03419740016863616
        v31: -0.1302770506673346
        v32: -0.02843904308309415
        v33: 0.3091513207508967
        vv11: 0.1330856202495863
        vv12: 0.04095268402002772
        vv13: -0.3152279263515935
        vv21: -0.31210177411975976
        vv22: 0.21219606648681263
        vv23: -0.10791629682197529
        vv31: -0.0897211218502752
        vv32: -0.6533413570939739
        vv33: 0.12441697213558013
        w11: 0.00023669125534728393
        w12: 0.0009058421854514105
        w13: -0.0010430894890660924
        w21: -0.00035679091778391246
        w22: 0.001192265839388829
        w23: -0.004283375490411548
        w31: -0.0018599224430278238
        w32: -0.0016103373052793544
        w33: 0.0001170501472620176
      joint2:
        kp: 15908.507172017353
        ki: 42.80643994928127
        kd: 337.60731212320695
        n: 431.1822753961229
        v11: -0.005101221650711066
        v12: -0.2708538234126342
        v13: -0.3088497596156061
        v21: -0.5619811152397539
        v22: 0.1566819687490477
        v23: 0.004459703931176158
        v31: -0.2833390695231556
        v32: 0.19252485520287074
        v33: -0.12220511010031437
        vv11: 0.019669714603934775
        vv12: -0.1445794793301315
        vv13: -0.6126816390479279
        vv21: -0.2525597715888828
        vv22: 0.010356415456483352
        vv23: -0.03244998547723217
        vv31: -0.24907108300818717
        vv32: 0.08723136623127978
        vv33: 0.07484678648203495
        w11: 0.0012723459459369
        w12: -0.0017118050221812695
        w13: 0.00031272575666784657
        w21: -7.923348446405713e-05
        w22: -0.0006035345048062183
        w23: 0.0010659524337974823
        w31: 0.002447573872262197
        w32: 0.004078495034666348
        w33: -0.0008957579953958928
      joint3:
        kp: 49771.957576619236
        ki: 91.86025269131298
        kd: 377.57046726764526
        n: 5927.225574032461
        v11: 0.22171682260022152
        v12: -0.08350687045794124
        v13: 0.10342474849594052
        v21: -0.3623940360773564
        v22: 0.0945781676791333
        v23: 0.368210003192848
        v31: 0.5488469655968785
        v32: -0.4059000262667332
        v33: 0.8063700919068454
        vv11: 0.028068361420077764
        vv12: -0.1443163178078421
        vv13: -0.20143271484923345
        vv21: -0.05635046894513305
        vv22: -0.24336352248796136
        vv23: -0.18219713568406412
        vv31: -0.21907669462275653
        vv32: -0.5919821532481997
        vv33: -0.23306163979779213
        w11: 0.0012993730268756817
        w12: 7.008334794145667e-06
        w13: -0.0013012796413996996
        w21: 0.0003439178320573561
        w22: 0.003097609048598204
        w23: 0.0026627015572018185
        w31: -0.0017407656372822654
        w32: -0.0005491312295605136
        w33: -0.0009405815603060211
