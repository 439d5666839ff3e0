"""Scenario files: schema, loading and overrides, controller plug-ins and trajectories."""
