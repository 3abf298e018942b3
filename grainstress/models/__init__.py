"""Model definitions: the state each model carries, its coefficients and its kernel plan."""
