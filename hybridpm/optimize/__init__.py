"""Design for a task: construction parameters optimised against what the manipulator must do."""
