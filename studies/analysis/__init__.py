"""Linear analysis: the closed loop linearised, stability margins, the thrust limit's report."""
