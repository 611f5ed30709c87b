"""Run the docstring examples of the core modules: they are documentation that must stay true."""

import doctest
import importlib

import pytest

CORE_MODULES = ["explorer", "explorer.core.validation", "explorer.core.vectors", "explorer.core.material",
                "explorer.core.lights", "explorer.core.scene", "explorer.core.plan", "explorer.core.shading",
                "explorer.core.balance", "explorer.core.models", "explorer.core.pointwise",
                "explorer.core.evaluate", "explorer.renderer.bands",
                # the transport's bounds (explorer serve)
                "explorer.web.server.outbox", "explorer.web.server.admission", "explorer.web.server.access",
                # the cards' sizes and the cost table's ranking (issue 24)
                "explorer.insight.mathimage", "explorer.web.session.cards", "explorer.web.session.screenshot",
                "explorer.web.session.accuracy"]


@pytest.mark.parametrize("name", CORE_MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0, f"{name} has no examples"
    assert result.failed == 0
