"""Node infrastructure shared by every package of the workspace (imports without rclpy)."""
