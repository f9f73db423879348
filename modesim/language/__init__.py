"""The layout language: grammar (``grammars/modesim.lark``), lexer and LALR
parser (:mod:`~modesim.language.parser`) and the immutable syntax tree
(:mod:`~modesim.language.syntax`).

``parse_script(text, filename)`` turns layout text into a
:class:`~modesim.language.syntax.Script`; :func:`modesim.api.parse` goes on to a
built :class:`~modesim.model.core.Model`.
"""

from modesim.language.parser import parse_script, tokenize
from modesim.language.syntax import Script

__all__ = ["Script", "parse_script", "tokenize"]
