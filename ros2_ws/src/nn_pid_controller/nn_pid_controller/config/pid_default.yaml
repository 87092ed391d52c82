# Gains of controller 'pid' (eq. 88 (baseline)): PID on the feedback-linearized loop with integral clamp (anti-windup).
# 4 parameters per joint, 12 in all. Load with
#   ros2 run nn_pid_controller controller --ros-args --params-file <this file>
# or -p gains_file:=<this file>.
# Baseline PID (controllers.pid) on the feedback-linearized loop e'' = -V, the same gains on every joint.
# Hand-picked: a triple closed-loop pole at -15 rad/s, (s + 15)^3 = s^3 + 45 s^2 + 675 s + 3375, so
# d = 45, p = 675, i = 3375 (V in rad/s^2 per rad); i_clamp = 100 rad/s^2 bounds the integral term.
# Measured (the first round's smooth path, 10 s at 1 ms, nominal arm, from train_ic1 and from train_ic2):
# max |e| after 2 s = 1.75e-5 rad (the floor set by the 1 ms sample-and-hold of the computed torque);
# on the paper path (the default now) 2.37e-5 rad from train_ic2.
/**:
  ros__parameters:
    controller: pid
    derivative_start: first_error
    gains:
      joint1:
        p: 675.0
        i: 3375.0
        d: 45.0
        i_clamp: 100.0
      joint2:
        p: 675.0
        i: 3375.0
        d: 45.0
        i_clamp: 100.0
      joint3:
        p: 675.0
        i: 3375.0
        d: 45.0
        i_clamp: 100.0
