"""The simulated world: the field hospital, the pymunk chair, the simulated cameras, the Monte-Carlo runner.
The sim may import lrm_nav.core; the core never imports the sim."""
