"""Collect this folder's tutorial notebooks as tests: nbmake executes each one, top to bottom.

Scoped to this folder (a conftest hook applies only below it), so the rest of
the suite needs no ``--nbmake`` and is unaffected; under ``--nbmake`` nbmake's
own hook collects them instead.
"""
from nbmake.pytest_items import NotebookFile


def pytest_collect_file(parent, file_path):
    if file_path.suffix == ".ipynb" and not parent.config.option.nbmake:
        return NotebookFile.from_parent(parent, path=file_path)
    return None
