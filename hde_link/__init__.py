"""hde-link: Heuristic Drift Elimination as a drop-in heading corrector."""

__version__ = "0.1.0"
