"""The main job and what it writes: the demo's missions through the real node graph, the soak run,
the recorder (bag, pictures, summary measures) and the fusion demo."""
