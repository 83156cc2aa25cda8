"""The documents' shown outputs (README.md, docs/*.md) against the commands that print them."""
