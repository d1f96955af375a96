"""The real parsers of ``exo-verify``, one module attribute each, for sphinx-argparse's ``:func:``.

``parser_<subcommand>()`` returns ``exo_verify.cli.main.build_parser(<subcommand>)``: the reference page
documents the parsers the program parses with, so it cannot drift from them.
"""

from exo_verify.cli.main import SUBCOMMANDS, build_parser


def __getattr__(name):
    sub = name.removeprefix("parser_")
    if name.startswith("parser_") and sub in SUBCOMMANDS:
        return lambda: build_parser(sub)
    raise AttributeError(name)
