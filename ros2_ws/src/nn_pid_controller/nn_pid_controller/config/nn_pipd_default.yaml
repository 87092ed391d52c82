# Gains of controller 'nn_pipd' (eqs. 89-98): Neural controller like PIPD (recurrent 4-node layer, paired layer, incremental output).
# 40 parameters per joint, 120 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
# NN-PIPD (eqs. 89-98), a hand-picked point inside the default bounds: a PD in network form.
# Output feedback vv14 = vv24 = vv34 = vv44 = -0.05 with w1..w4 = 5 gives beta = sum w_j vv_j4 = -1, so
# the incremental output (eq. 98) becomes positional: T = 5 (vv11 O1_1 + vv12 O1_4). With
# O1_1 = H(kp1 e) and O1_4 = H(kd D) (v11 = v44 = 1) and H'(0) = 1 the linearized controller is
# V = 5 * 10 * 8 e + 5 * 10 * 0.8 de/dt = 400 e + 40 de/dt (double pole at -20 rad/s). The I node is
# wired (v12 = 1) but ki = 0; all recurrent weights are 0.
# Measured (the first round's smooth path, 10 s at 1 ms, from train_ic1 and train_ic2): max |e| after 2 s = 5.9e-5 rad;
# on the paper path (the default now) 1.07e-4 rad from train_ic2.
/**:
  ros__parameters:
    controller: nn_pipd
    derivative_start: first_error
    gains:
      joint1:
        kp1: 8.0
        ki: 0.0
        kp2: 0.0
        kd: 0.8
        v11: 1.0
        v12: 1.0
        v13: 0.0
        v14: 0.0
        v21: 0.0
        v22: 0.0
        v23: 0.0
        v24: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.0
        v34: 0.0
        v41: 0.0
        v42: 0.0
        v43: 0.0
        v44: 1.0
        vv11: 10.0
        vv12: 10.0
        vv13: 0.0
        vv14: -0.05
        vv21: 0.0
        vv22: 0.0
        vv23: 0.0
        vv24: -0.05
        vv31: 0.0
        vv32: 0.0
        vv33: 0.0
        vv34: -0.05
        vv41: 0.0
        vv42: 0.0
        vv43: 0.0
        vv44: -0.05
        w1: 5.0
        w2: 5.0
        w3: 5.0
        w4: 5.0
      joint2:
        kp1: 8.0
        ki: 0.0
        kp2: 0.0
        kd: 0.8
        v11: 1.0
        v12: 1.0
        v13: 0.0
        v14: 0.0
        v21: 0.0
        v22: 0.0
        v23: 0.0
        v24: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.0
        v34: 0.0
        v41: 0.0
        v42: 0.0
        v43: 0.0
        v44: 1.0
        vv11: 10.0
        vv12: 10.0
        vv13: 0.0
        vv14: -0.05
        vv21: 0.0
        vv22: 0.0
        vv23: 0.0
        vv24: -0.05
        vv31: 0.0
        vv32: 0.0
        vv33: 0.0
        vv34: -0.05
        vv41: 0.0
        vv42: 0.0
        vv43: 0.0
        vv44: -0.05
        w1: 5.0
        w2: 5.0
        w3: 5.0
        w4: 5.0
      joint3:
        kp1: 8.0
        ki: 0.0
        kp2: 0.0
        kd: 0.8
        v11: 1.0
        v12: 1.0
        v13: 0.0
        v14: 0.0
        v21: 0.0
        v22: 0.0
        v23: 0.0
        v24: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.0
        v34: 0.0
        v41: 0.0
        v42: 0.0
        v43: 0.0
        v44: 1.0
        vv11: 10.0
        vv12: 10.0
        vv13: 0.0
        vv14: -0.05
        vv21: 0.0
        vv22: 0.0
        vv23: 0.0
        vv24: -0.05
        vv31: 0.0
        vv32: 0.0
        vv33: 0.0
        vv34: -0.05
        vv41: 0.0
        vv42: 0.0
        vv43: 0.0
        vv44: -0.05
        w1: 5.0
        w2: 5.0
        w3: 5.0
        w4: 5.0
