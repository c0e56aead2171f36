"""One module per hazard layer: each turns its input (DEM, labels + depth, cloud, depth) into a risk array."""
