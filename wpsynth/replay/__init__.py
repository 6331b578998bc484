"""Replaying and showing motions: the MuJoCo physics replay and the report-style figures."""
