"""Commands of the source tree, run as scripts (`python tests/tools/NAME.py`); tests
import their functions."""
