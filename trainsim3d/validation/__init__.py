"""Measured runs: reading, replaying, comparing, diagnosing (``docs/measured-run-format.md``)."""
