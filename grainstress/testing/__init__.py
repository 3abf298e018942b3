"""Test helpers shipped with the package (backend equivalence harness)."""
