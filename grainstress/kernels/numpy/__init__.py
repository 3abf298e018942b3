"""The NumPy reference backend: the yardstick every other kernel is tested against."""
