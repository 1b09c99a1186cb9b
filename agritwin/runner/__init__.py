"""Runs scenarios headless: drives the simulation clock, the on-board loops, and writes metrics and reports."""
