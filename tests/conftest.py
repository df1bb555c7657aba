import hybridloop  # noqa: F401, I001  (first: one host BLAS thread, set before NumPy loads)
import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402


@pytest.fixture
def figures(monkeypatch):
    """The matplotlib figures a run saves, by name (still inspectable after closing)."""
    from hybridloop.workflows.runner import RunContext

    kept: dict = {}
    original = RunContext.save_figure

    def save(self, name, fig):
        kept[name] = fig
        return original(self, name, fig)

    monkeypatch.setattr(RunContext, "save_figure", save)
    return kept
