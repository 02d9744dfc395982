"""Debian's headless Chromium driven by selenium, for the tests that load a page.

One place for the flags this machine needs (no background networking: its closed network
refuses those connections) and for the skip when no browser is installed.
"""

from __future__ import annotations

import shutil

import pytest

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def start_chromium(logging: bool = False):
    """A selenium Chrome driver on Debian's chromium (1400 x 1000), or a pytest skip that
    says what to install. ``logging``: keep the browser console for the test to read."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_path = shutil.which("chromedriver")
    if not (chromium and driver_path):
        pytest.skip(
            "no headless browser: install Debian's chromium and chromium-driver "
            "(apt-get install chromium chromium-driver; .ci/run does)"
        )
    webdriver = pytest.importorskip(
        "selenium.webdriver", reason="selenium is missing (pip install -e '.[test]')"
    )
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = chromium
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument("--window-size=1400,1000")
    if logging:
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        return webdriver.Chrome(service=Service(driver_path), options=opts)
    except Exception as exc:  # a browser that will not start is "no browser" here
        pytest.skip(f"chromium did not start: {str(exc).splitlines()[0]}")
