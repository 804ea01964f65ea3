"""The hand-position DSC trajectory-tracking controller (spec section 5)."""
