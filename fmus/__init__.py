"""FMU packaging: the pythonfmu slaves of the plant and the controller, and their build."""
