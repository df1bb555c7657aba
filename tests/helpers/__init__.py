"""What several test modules share: scenario fragments, the invalid corpus's headers, a real
Dask cluster, figure checks, textbook bifurcation systems.

A test module imports shared code from here (or gets it as a fixture of ``conftest.py``),
never from another test module, so each test file reads and runs on its own
(``tests/test_architecture.py`` checks it).
"""
