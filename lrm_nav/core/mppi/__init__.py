"""Risk-aware MPPI (Williams et al. 2017) in the layout of Nav2's nav2_mppi_controller: motion model,
critics, optimizer, and the global route it tracks, each in its own module."""
