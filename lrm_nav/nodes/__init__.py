"""One thin rclpy node per executable: declare parameters, convert with lrm_nav.io, call lrm_nav.core, publish."""
