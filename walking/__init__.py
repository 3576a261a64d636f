"""Walking: gaits, stance/impact maps and the ``rotto`` command line on top of :mod:`rotto_dyn`."""
