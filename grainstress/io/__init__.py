"""Results files (HDF5) and provenance."""
from grainstress.io.hdf5 import ResultsFileError, read_raw, write

__all__ = ["ResultsFileError", "read_raw", "write"]
