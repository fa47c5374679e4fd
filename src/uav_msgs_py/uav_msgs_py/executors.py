"""The rclpy executors a node process may spin, and the default both a bare node and the launcher
use (pure: the launch plan reads it without importing rclpy)."""

EXECUTORS = ("single", "events")
"""``single``: rclpy's SingleThreadedExecutor; ``events``: rclpy's EventsExecutor (about half the
per-message cost)."""
DEFAULT_EXECUTOR = "events"
