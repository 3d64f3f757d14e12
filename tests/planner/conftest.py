from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture
def recontamination_floor_path() -> Path:
    return DATA / "f96a56c72984907a11d3eacd7cc7515e.json"
