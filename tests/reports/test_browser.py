"""The report as a person sees it: opened in a real headless Chromium (Selenium). Every image
loads, the console stays clean, the verdict is visible and nothing is fetched from outside
the file. Skipped only where no Chromium can be had (CI sets AGILE_WRIST_REQUIRE_BROWSER=1,
which turns the skip into a failure)."""

from __future__ import annotations

import json
import os
import shutil

import pytest

from agile_wrist.cli import main

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def _no_browser(why: str):
    if os.environ.get("AGILE_WRIST_REQUIRE_BROWSER"):
        pytest.fail(f"a browser is required here (AGILE_WRIST_REQUIRE_BROWSER): {why}")
    pytest.skip(f"no browser on this machine: {why}")


@pytest.fixture(scope="module")
def chromium():
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _no_browser("selenium is not installed (pip install '.[test]')")
    binary = next((b for b in map(shutil.which, BROWSERS) if b), None)
    driver_path = shutil.which("chromedriver")
    if binary is None or driver_path is None:
        _no_browser(
            "no chromium and chromedriver on the PATH (apt-get install chromium chromium-driver)"
        )
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1280,2000",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    yield driver
    driver.quit()


def _requests(driver) -> list[str]:
    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls


@pytest.mark.parametrize(
    "config, verdict",
    [
        ("staicu_report.yaml", "NOT FEASIBLE"),
        ("staicu_example.yaml", "FEASIBLE"),
    ],
)
def test_report_in_a_real_browser(tmp_path, chromium, config, verdict):
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = tmp_path / "report"
    code = main(["report", os.path.join(root, "configs", config), "--out", str(out)])
    assert code == (1 if verdict.startswith("NOT") else 0)
    page = (out / "report.html").resolve().as_uri()
    chromium.get_log("performance")  # start from a clean log
    chromium.get(page)
    images = chromium.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth,"
        " i.naturalHeight]);"
    )
    assert len(images) == 4
    for alt, complete, width, height in images:
        assert complete and width > 0 and height > 0, alt
    errors = [e for e in chromium.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert errors == []
    box = chromium.find_element("css selector", ".verdict")
    assert box.is_displayed() and box.text.startswith(verdict)
    assert box.size["height"] > 0 and box.location["y"] < 400  # at the top of the page
    urls = _requests(chromium)
    assert page in urls
    outside = [u for u in urls if not (u.startswith("data:") or u == page)]
    assert outside == []


def test_the_checks_catch_a_page_that_fetches_from_outside(tmp_path, chromium):
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><body><div class='verdict'>FEASIBLE</div>"
        "<img alt='x' src='http://127.0.0.1:9/x.png'></body></html>"
    )
    chromium.get_log("performance")
    chromium.get(page.as_uri())
    ((_, _, width, _),) = chromium.execute_script(
        "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth,"
        " i.naturalHeight]);"
    )
    assert width == 0
    assert "http://127.0.0.1:9/x.png" in _requests(chromium)
    assert any(e["level"] == "SEVERE" for e in chromium.get_log("browser"))
