"""``python -m evcli``: the same as the ``evsim`` console script."""

from evcli.launch import main

main()
