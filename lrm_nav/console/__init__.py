"""The dispatch console (``lrm_console``): transport requests, a live map and a stop button over the stack."""
