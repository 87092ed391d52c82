# Gains of controller 'elnn_pid' (eqs. 113-122): Elman neural network like PID (context layers with self-feedback).
# 48 parameters per joint, 144 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
# ELNN-PID (eqs. 113-122), a hand-picked point inside the default bounds: a PID in network form.
# v = I and vv = 10 I (identity), w = (10, 10, 10), zero context weights, so with H'(0) = 1/2
# V ~ 0.5 * 100 * (kp e + ki I + kd D) = 675 e + 3375 int(e) + 45 de/dt: a triple closed-loop pole at
# -15 rad/s (kp = 13.5, ki = 67.5, kd = 0.9).
# Measured (the first round's smooth path, 10 s at 1 ms, from train_ic1 and train_ic2): max |e| after 2 s = 1.75e-5 rad;
# on the paper path (the default now) 2.38e-5 rad from train_ic2.
/**:
  ros__parameters:
    controller: elnn_pid
    derivative_start: first_error
    gains:
      joint1:
        kp: 13.5
        ki: 67.5
        kd: 0.9
        v11: 1.0
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 1.0
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 1.0
        vc11: 0.0
        vc12: 0.0
        vc13: 0.0
        vc21: 0.0
        vc22: 0.0
        vc23: 0.0
        vc31: 0.0
        vc32: 0.0
        vc33: 0.0
        p1: 0.0
        p2: 0.0
        p3: 0.0
        vv11: 10.0
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 10.0
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 10.0
        vvc11: 0.0
        vvc12: 0.0
        vvc13: 0.0
        vvc21: 0.0
        vvc22: 0.0
        vvc23: 0.0
        vvc31: 0.0
        vvc32: 0.0
        vvc33: 0.0
        pp1: 0.0
        pp2: 0.0
        pp3: 0.0
        w1: 10.0
        w2: 10.0
        w3: 10.0
      joint2:
        kp: 13.5
        ki: 67.5
        kd: 0.9
        v11: 1.0
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 1.0
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 1.0
        vc11: 0.0
        vc12: 0.0
        vc13: 0.0
        vc21: 0.0
        vc22: 0.0
        vc23: 0.0
        vc31: 0.0
        vc32: 0.0
        vc33: 0.0
        p1: 0.0
        p2: 0.0
        p3: 0.0
        vv11: 10.0
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 10.0
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 10.0
        vvc11: 0.0
        vvc12: 0.0
        vvc13: 0.0
        vvc21: 0.0
        vvc22: 0.0
        vvc23: 0.0
        vvc31: 0.0
        vvc32: 0.0
        vvc33: 0.0
        pp1: 0.0
        pp2: 0.0
        pp3: 0.0
        w1: 10.0
        w2: 10.0
        w3: 10.0
      joint3:
        kp: 13.5
        ki: 67.5
        kd: 0.9
        v11: 1.0
        v12: 0.0
        v13: 0.0
        v21: 0.0
        v22: 1.0
        v23: 0.0
        v31: 0.0
        v32: 0.0
        v33: 1.0
        vc11: 0.0
        vc12: 0.0
        vc13: 0.0
        vc21: 0.0
        vc22: 0.0
        vc23: 0.0
        vc31: 0.0
        vc32: 0.0
        vc33: 0.0
        p1: 0.0
        p2: 0.0
        p3: 0.0
        vv11: 10.0
        vv12: 0.0
        vv13: 0.0
        vv21: 0.0
        vv22: 10.0
        vv23: 0.0
        vv31: 0.0
        vv32: 0.0
        vv33: 10.0
        vvc11: 0.0
        vvc12: 0.0
        vvc13: 0.0
        vvc21: 0.0
        vvc22: 0.0
        vvc23: 0.0
        vvc31: 0.0
        vvc32: 0.0
        vvc33: 0.0
        pp1: 0.0
        pp2: 0.0
        pp3: 0.0
        w1: 10.0
        w2: 10.0
        w3: 10.0
