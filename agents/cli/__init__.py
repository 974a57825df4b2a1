"""The ``evaluate-agents`` command and the agent registry.

Agent names, their options and ``module:Class`` plugins.
"""
