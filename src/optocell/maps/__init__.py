"""Traction maps: reading, measuring and fitting the layer model to them (issue 18)."""
