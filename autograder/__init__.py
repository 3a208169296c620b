"""Grading for the Robotics I course: variants, release, sandboxed grading, feedback."""
