"""Whole-process peer scripts the commands are timed against (benchmarks/commands.py)."""
