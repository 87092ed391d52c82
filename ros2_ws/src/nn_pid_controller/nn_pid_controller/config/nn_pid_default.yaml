# Gains of controller 'nn_pid' (eqs. 99-112): Neural network + PID with N/(s+N) filtered derivative.
# 31 parameters per joint, 93 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
# NN+PID (eqs. 99-112), a hand-picked point inside the default bounds: the PID part has a triple
# closed-loop pole at -15 rad/s (kp = 675, ki = 3375, kd = 45), derivative filter n = 500 rad/s, and a
# small network: v = vv = 0.1 I (identity), w = 1e-4 I, so |O3_i| <= 1e-4 (the network terms are
# bounded offsets of e, its integral and the filtered derivative).
# Measured (the first round's smooth path, 10 s at 1 ms, from train_ic1 and train_ic2): max |e| after 2 s = 1.75e-5 rad;
# on the paper path (the default now) 2.38e-5 rad from train_ic2.
/**:
  ros__parameters:
    controller: nn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 675.0
        ki: 3375.0
        kd: 45.0
        n: 500.0
        v11: 0.1
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 0.1
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.1
        vv11: 0.1
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 0.1
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 0.1
        w11: 0.0001
        w12: 0.0
        w13: 0.0
        w21: 0.0
        w22: 0.0001
        w23: 0.0
        w31: 0.0
        w32: 0.0
        w33: 0.0001
      joint2:
        kp: 675.0
        ki: 3375.0
        kd: 45.0
        n: 500.0
        v11: 0.1
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 0.1
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.1
        vv11: 0.1
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 0.1
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 0.1
        w11: 0.0001
        w12: 0.0
        w13: 0.0
        w21: 0.0
        w22: 0.0001
        w23: 0.0
        w31: 0.0
        w32: 0.0
        w33: 0.0001
      joint3:
        kp: 675.0
        ki: 3375.0
        kd: 45.0
        n: 500.0
        v11: 0.1
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 0.1
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 0.1
        vv11: 0.1
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 0.1
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 0.1
        w11: 0.0001
        w12: 0.0
        w13: 0.0
        w21: 0.0
        w22: 0.0001
        w23: 0.0
        w31: 0.0
        w32: 0.0
        w33: 0.0001
