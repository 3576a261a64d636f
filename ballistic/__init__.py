"""Ballistic walking: the thesis's passive swing-phase models built on :mod:`rotto_dyn`."""
