"""Offline analysis of logged sessions: replanning and plots, above the bag and node layers."""
