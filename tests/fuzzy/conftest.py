import pathlib

import pytest

FIXTURES = pathlib.Path(__file__).resolve().parents[1] / "fixtures"


@pytest.fixture(scope="session")
def fixtures_dir():
    return FIXTURES


@pytest.fixture(scope="session")
def paper():
    from spherectl.fuzzy import paper_fis

    return paper_fis()


@pytest.fixture(scope="session")
def paper_np():
    from spherectl.fuzzy import paper_fis

    return paper_fis(backend="numpy")
