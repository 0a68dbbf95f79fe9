"""mkdocs hook: the command-line reference rendered from the argument parser itself, so that
the page cannot drift from ``gsp-jax --help``."""

import argparse
import os

MARKER = "<!-- gsp-jax help -->"


def _help_sections() -> str:
    from gsp_jax.cli import build_parser

    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal; fixed for a stable page
    try:
        parser = build_parser()
        (subparsers,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        parts = ["## gsp-jax", "", "```text", parser.format_help().rstrip(), "```", ""]
        for name, command in subparsers.choices.items():
            help_text = command.format_help().rstrip()
            parts += [f"## gsp-jax {name}", "", "```text", help_text, "```", ""]
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns
    return "\n".join(parts)


def on_page_markdown(markdown, page, config, files):
    if MARKER in markdown:
        return markdown.replace(MARKER, _help_sections())
    return markdown
