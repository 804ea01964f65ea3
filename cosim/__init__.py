"""Co-simulation master and command line of the QAUV FMUs."""
