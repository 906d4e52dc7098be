"""``python -m evcli``: the same as the ``evsim`` console script."""

from evcli import main

main()
