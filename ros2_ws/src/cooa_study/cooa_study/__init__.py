"""The paper study: reproduce, the report with statistics, the optimizer comparison (no rclpy)."""
