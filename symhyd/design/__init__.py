"""symhyd.design."""
