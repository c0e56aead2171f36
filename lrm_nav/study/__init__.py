"""The paired Monte-Carlo study of the fusion methods (the paper's Table I): trials, the runner that drives
the stack's pipeline through the simulated field hospital, the tables, and ``python -m lrm_nav.study``."""
