"""Observables: exactly mergeable statistics and the output layout."""
