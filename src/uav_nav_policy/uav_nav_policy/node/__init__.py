"""The policy node's runtime: the rclpy adapters (policy_node, policy_container) and the pure
cores they sit on (when to decide, what a UAV knows, the decision, health, online SINR learning)."""
