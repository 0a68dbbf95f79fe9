"""The ``gsp-jax`` command line: one module per command, each parse -> one library call ->
render."""

from ._main import build_parser as build_parser
from ._main import main as main
