"""Shared pytest set-up."""


def pytest_configure(config):
    # tests/test_browser.py: run after the book build (`make test`), deselected
    # in the unit stage with -m "not browser".
    config.addinivalue_line(
        "markers", "browser: opens the built book (_build/html) in headless Chromium"
    )
