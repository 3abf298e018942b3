"""Formulae of the 2+1-D tensorial model, bound per backend."""
