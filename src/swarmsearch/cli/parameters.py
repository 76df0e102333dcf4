"""``swarmsearch parameters``: every parameter ``--set`` takes, its default and meaning.

::

    swarmsearch parameters                  # every block
    swarmsearch parameters search           # one block
    swarmsearch parameters search.loop      # one parameter
    swarmsearch parameters --markdown       # docs/parameters.md
"""

from __future__ import annotations

import argparse
import shutil
import textwrap

from swarmsearch.errors import InputError

COMMAND = "parameters"


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        COMMAND,
        help="list the parameters --set takes: defaults and meanings (docs/parameters.md)",
    )
    p.add_argument(
        "name", nargs="?", help="a block (search) or one parameter (search.loop); default all"
    )
    p.add_argument("--markdown", action="store_true", help="print docs/parameters.md")


def run(args: argparse.Namespace) -> int:
    from swarmsearch.inputs import unknown_key
    from swarmsearch.sim.parameter_docs import block_classes, markdown, parameter_docs

    if args.markdown:
        if args.name:
            raise InputError("", "parameters", "--markdown prints every block; give no name")
        print(markdown(), end="")
        return 0
    docs = parameter_docs()
    if args.name:
        block, _, field = args.name.partition(".")
        blocks = list(dict.fromkeys(d.block for d in docs))
        if block not in blocks:
            raise InputError("", args.name, unknown_key(block, blocks, what="block"))
        docs = [d for d in docs if d.block == block]
        if field:
            names = [d.name for d in docs]
            if field not in names:
                raise InputError("", args.name, unknown_key(field, names, what="parameter"))
            docs = [d for d in docs if d.name == field]
    width = min(100, shutil.get_terminal_size((100, 24)).columns)
    classes = block_classes()
    shown = None
    for d in docs:
        if d.block != shown:
            if shown is not None:
                print()
            print(f"[{d.block}]  ({classes[d.block].__name__})")
            shown = d.block
        print(f"  {d.key} = {d.default_text}")
        text = d.text + (f" ({d.note}.)" if d.note else "")
        for line in textwrap.wrap(text, width=width - 6):
            print(f"      {line}")
    return 0
