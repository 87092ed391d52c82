"""Three-link planar arm: the model (:mod:`.dynamics`), reference paths (:mod:`.trajectories`),
the paper's scenarios (:mod:`.scenarios`) and the 1 kHz plant node (:mod:`.plant_node`).

Everything but the node imports without rclpy.
"""
