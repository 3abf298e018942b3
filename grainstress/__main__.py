"""``python -m grainstress`` works like the ``grainstress`` command."""
from grainstress.cli import main

if __name__ == "__main__":
    main()
