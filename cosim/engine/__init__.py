"""The co-simulation engine: a System checked into a Plan, the master that steps it, FMU instances and result files."""
