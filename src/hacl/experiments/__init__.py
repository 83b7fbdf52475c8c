"""Experiments: one function each, producing a table and its plots."""
