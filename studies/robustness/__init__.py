"""Robustness studies: the sweep specs of model error, currents and thruster lag, and their reports."""
