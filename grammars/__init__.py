"""The layout grammar, ``modesim.lark``, shipped as the package data
``modesim.grammars`` (pyproject.toml maps this folder into the package; this file
makes it a regular package, which editable installs need to find it)."""
