"""symhyd.models."""
