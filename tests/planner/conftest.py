from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture
def recontamination_floor_path() -> Path:
    return DATA / "18ba005a3e803acdb2a601310c6bf99e.json"


@pytest.fixture
def office_10_path() -> Path:
    return DATA / "office-10-doors-1.5.json"
