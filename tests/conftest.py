"""Test-run settings shared by every test file."""


def pytest_collection_modifyitems(session, config, items):
    """Run the slow tests first: a long notebook started last keeps one core busy while the other idles."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)  # stable: file order otherwise
