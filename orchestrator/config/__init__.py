"""Scenario files: YAML read once, checked, every problem reported with its key path."""
