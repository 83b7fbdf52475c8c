"""Evaluation: metrics, statistics and plots of trained policies and curricula."""
