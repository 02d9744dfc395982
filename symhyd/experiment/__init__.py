"""symhyd.experiment."""
