"""``python -m grainstress`` works like the ``grainstress`` command."""
from .cli import main

if __name__ == "__main__":
    main()
