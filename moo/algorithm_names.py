"""The search algorithms a study may name (``moo.search.algorithms`` builds them). A module of
its own, free of heavy imports, so that the command line's parser can offer them as choices."""

ALGORITHMS = ("nsga2", "nsga3", "smsemoa", "agemoea2")
DEFAULT_ALGORITHM = "nsga2"

__all__ = ["ALGORITHMS", "DEFAULT_ALGORITHM"]
