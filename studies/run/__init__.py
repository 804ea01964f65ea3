"""One run of the default system: the paper's plant and controller, and the report it ends with."""
