"""symhyd.report."""
