"""``python -m rcstream`` is the ``rcstream`` console script."""
import sys

from .cli import main

sys.exit(main())
