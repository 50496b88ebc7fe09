import copy
import tomllib

import pytest

from piezocrawl.config import preset_path


@pytest.fixture
def paper_dict():
    """A fresh, editable copy of the paper preset as parsed TOML."""
    return copy.deepcopy(tomllib.loads(preset_path("paper").read_text()))


@pytest.fixture
def paper_text():
    return preset_path("paper").read_text()
