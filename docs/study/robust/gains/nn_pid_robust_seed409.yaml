# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
#   tuned_by: cooa_tuner tune (coot)
#   controller: nn_pid
#   seed: 409
#   population: 100
#   iterations: 500
#   budget: 50000
#   iteration: 500
#   objective: robust
#   training_set: built-in (seed 2404, 6 episodes)
#   velocity_penalty: 100.0
#   training_scenarios: ['train_ic1', 'train_ic2', 'robust_00', 'robust_01', 'robust_02', 'robust_03', 'robust_04', 'robust_05']
#   training_cost: 0.0007672363151211387
#   command: ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=409 -p output_dir:=runs/robust/tune/nn_pid_robust_seed409 -p objective:=robust -p server_wait:=0.0 -p record:=false
# header: {"tuned_by": "cooa_tuner tune (coot)", "controller": "nn_pid", "seed": 409, "population": 100, "iterations": 500, "budget": 50000, "iteration": 500, "objective": "robust", "training_set": "built-in (seed 2404, 6 episodes)", "velocity_penalty": 100.0, "training_scenarios": ["train_ic1", "train_ic2", "robust_00", "robust_01", "robust_02", "robust_03", "robust_04", "robust_05"], "training_cost": 0.0007672363151211387, "command": "ros2 run cooa_tuner tune --ros-args -p controller:=nn_pid -p population:=100 -p iterations:=500 -p seed:=409 -p output_dir:=runs/robust/tune/nn_pid_robust_seed409 -p objective:=robust -p server_wait:=0.0 -p record:=false"}
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 6252.000952484083
        ki: 9337.603805660221
        kd: 145.8973829530955
        n: 1918.7571711478056
        v11: -0.5440342055200275
        v12: 0.5380695574917104
        v13: -0.3281687063404335
        v21: -0.43901701382499814
        v22: 0.787041927164731
        v23: -0.6237554169716065
        v31: -0.9954680417194959
        v32: -0.37074228532049597
        v33: 0.2423003415398331
        vv11: -0.2263766417426772
        vv12: 0.3764756497407526
        vv13: 0.08752520390850509
        vv21: -0.18936914163930907
        vv22: 0.16751357492800698
        vv23: 0.49961796645444717
        vv31: 0.5775160211474547
        vv32: 0.10915672541563431
        vv33: -0.5197578209857635
        w11: -0.003961610096868269
        w12: 0.006756526367824492
        w13: -0.00380465787548429
        w21: -0.004831835932635428
        w22: 0.009672266427880997
        w23: 0.004926207730016907
        w31: 4.081880375955781e-05
        w32: 0.003606225556404977
        w33: -0.0024301108828732555
      joint2:
        kp: 37611.38631373938
        ki: 17851.36709919879
        kd: 313.8279241600091
        n: 4288.26392030667
        v11: 0.11388454793358754
        v12: -0.3625564301691347
        v13: 0.40951867939284564
        v21: -0.17025915155765733
        v22: -0.053228167736342126
        v23: -0.9895398274615722
        v31: -0.250868178250154
        v32: 0.08284845657448837
        v33: -0.011430547801243859
        vv11: 0.978817689546199
        vv12: 0.43880178030352196
        vv13: 0.1544056385562902
        vv21: 0.8223711818615707
        vv22: 0.72425121694875
        vv23: -0.04738400641493822
        vv31: -0.484048192076652
        vv32: 0.1870983357855976
        vv33: -0.9298179559385706
        w11: 0.00800472148198468
        w12: -6.7529683911604464e-06
        w13: -0.003978429589884868
        w21: -0.0010796727120657068
        w22: -0.002888984980692023
        w23: -0.0031298407670654893
        w31: -0.0020110175359226686
        w32: -0.003991910981972601
        w33: -0.000836148673799415
      joint3:
        kp: 52614.658172155796
        ki: 9.498868723859932
        kd: 326.51083894688514
        n: 9886.798441568257
        v11: -0.5286143495336512
        v12: -0.38591261671320176
        v13: 0.37589987674119
        v21: -0.6611799768682852
        v22: -0.32224398891783895
        v23: -0.9859858913357723
        v31: -0.13606239874578052
        v32: -0.5878482105784734
        v33: -0.7556646513125259
        vv11: -0.5449286462966455
        vv12: 0.2376786332453053
        vv13: -0.16542526041565178
        vv21: 0.9988150957580487
        vv22: 0.05442065053349597
        vv23: 0.05998325039133983
        vv31: 0.11939669299652714
        vv32: 0.5431626942100479
        vv33: -0.07850863378697001
        w11: 0.001075982678443055
        w12: -0.0024179344401241507
        w13: 0.003638236649867397
        w21: 0.005707722859457034
        w22: -0.0031172370775746747
        w23: 0.006735197049905082
        w31: 0.009334371268565195
        w32: -0.005505226624970716
        w33: -0.009971680772694403
