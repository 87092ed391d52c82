"""NN-enhanced PID controllers of the paper (section 4), a PID baseline, the feedback-linearization
loop (section 3), gains files and the controller node. Everything but the
node imports without rclpy.
"""
