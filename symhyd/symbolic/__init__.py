"""symhyd.symbolic."""
