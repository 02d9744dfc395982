"""symhyd.models.hydraulic_cylinder."""
