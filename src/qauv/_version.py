"""The package's version, in a module of its own so that the parts that record it need not import qauv."""
__version__ = "0.2.0"
