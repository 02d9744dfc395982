"""Identification from measured data: fit θ by multiple shooting, report what the data
determine (groups, scales, intervals, unidentifiable families), and place the cylinder on
the (D*, A*, P*) map."""
