"""The real parsers of ``exo-verify``, one module attribute each, for sphinx-argparse's ``:func:``.

``parser_<subcommand>()`` returns ``exo_verify.cli.main.build_parser(<subcommand>)``: the reference page
documents the parsers the program parses with, so it cannot drift from them.  Only the characters
reStructuredText would read as markup (``|x|``, ``*``, a trailing ``_``) are escaped in the help texts.
"""

import re

from exo_verify.cli.main import SUBCOMMANDS, build_parser


def _rst(text):
    return text if text is None else re.sub(r"([|*`_\\])", r"\\\1", text)


def _escaped(parser):
    parser.description = _rst(parser.description)
    for action in parser._actions:
        if action.help and action.help != "==SUPPRESS==":
            action.help = _rst(action.help)
    return parser


def __getattr__(name):
    sub = name.removeprefix("parser_")
    if name.startswith("parser_") and sub in SUBCOMMANDS:
        return lambda: _escaped(build_parser(sub))
    raise AttributeError(name)
