"""``python -m jaxflutter``: the command line."""

from .cli import console_main

console_main()
