"""symhyd.numeric."""
