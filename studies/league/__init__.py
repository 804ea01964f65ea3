"""The league: controllers (ours and users' FMUs) compared on the same robustness studies."""
