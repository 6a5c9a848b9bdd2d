"""setuptools' build folder goes to a temporary directory, so that ``pip install .`` leaves no
``build/`` in the checkout (``pyproject.toml`` holds everything else)."""

import tempfile

from setuptools import setup

setup(options={"build": {"build_base": tempfile.mkdtemp(prefix="cedo-build-")}})
