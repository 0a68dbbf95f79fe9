"""The paper's §7 example: its manipulator, motion, tables and the report."""

from ._example import ILLUSTRATIVE_LEGS as ILLUSTRATIVE_LEGS
from ._example import PAPER_EXTERNAL_WRENCH as PAPER_EXTERNAL_WRENCH
from ._example import PAPER_TABLE2 as PAPER_TABLE2
from ._example import PAPER_TABLE3 as PAPER_TABLE3
from ._example import PaperExample as PaperExample
from ._example import paper_example as paper_example
from ._example import paper_motion as paper_motion
from ._report import format_paper_report as format_paper_report
from ._report import paper_report as paper_report
