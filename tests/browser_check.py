"""Open a replay page in headless Chromium (Selenium + chromedriver) and look at it.

Used by tests/e2e/test_browser.py; also runnable by hand:
``python tests/browser_check.py out/demo/plan.html`` prints what it saw.
"""

from __future__ import annotations

import contextlib
import io
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1200,800",
)


def find_browser() -> tuple[str, str] | None:
    """(chromium, chromedriver) executables on PATH, or None."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


@dataclass(frozen=True, eq=False)
class PageLook:
    """What the browser showed.

    errors: console messages of level SEVERE (errors and uncaught exceptions).
    ready: whether the page drew its first frame.
    before, after: (h, w, 3) uint8 screenshots of the canvas before and after
        pressing Play and waiting.
    steps: the entries of the step list.
    probe: what the ``probe`` script returned (None without one).
    """

    errors: tuple[str, ...]
    ready: bool
    before: np.ndarray
    after: np.ndarray
    steps: tuple[str, ...]
    probe: object = None


def _canvas_png(driver, element) -> np.ndarray:  # type: ignore[no-untyped-def]
    from PIL import Image

    png = element.screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


@contextlib.contextmanager
def open_page(page: Path) -> Iterator[Any]:
    """A headless Chromium (Selenium driver) showing ``page``, once it drew its first
    frame (``TimeoutError`` if it never does); its console is logged at every level."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.support.ui import WebDriverWait

    found = find_browser()
    if found is None:
        raise RuntimeError("chromium and chromedriver are not installed")
    browser, driver_path = found
    with tempfile.TemporaryDirectory() as profile:
        options = webdriver.ChromeOptions()
        options.binary_location = browser
        for flag in CHROMIUM_FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={profile}")
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        driver = webdriver.Chrome(options=options, service=Service(driver_path))
        try:
            driver.set_page_load_timeout(60)
            driver.get(Path(page).resolve().as_uri())
            try:
                WebDriverWait(driver, 30).until(
                    lambda d: d.execute_script("return document.body.dataset.ready === '1'")
                )
            except Exception as e:
                raise TimeoutError("the page never drew its first frame") from e
            yield driver
        finally:
            driver.quit()


def canvas_png(driver: Any) -> np.ndarray:
    """(h, w, 3) uint8 screenshot of the page's canvas."""
    from selenium.webdriver.common.by import By

    return _canvas_png(driver, driver.find_element(By.ID, "view"))


def severe_errors(driver: Any) -> tuple[str, ...]:
    """Console messages of level SEVERE since the last call."""
    return tuple(e["message"] for e in driver.get_log("browser") if e.get("level") == "SEVERE")


def look_at_page(
    page: Path, play_s: float = 1.5, speed: str = "4", probe: str | None = None
) -> PageLook:
    """Load ``page``, screenshot the canvas, press Play (at ``speed``), wait, screenshot again.

    probe: a JavaScript expression evaluated at the end (its value is ``PageLook.probe``).
    """
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    empty = np.zeros((0, 0, 3), dtype=np.uint8)
    try:
        with open_page(page) as driver:
            canvas = driver.find_element(By.ID, "view")
            before = _canvas_png(driver, canvas)
            Select(driver.find_element(By.ID, "speed")).select_by_value(speed)
            driver.find_element(By.ID, "play").click()
            time.sleep(play_s)
            after = _canvas_png(driver, canvas)
            steps = tuple(li.text for li in driver.find_elements(By.CSS_SELECTOR, "#steps li"))
            probed = None if probe is None else driver.execute_script(f"return ({probe});")
            errors = severe_errors(driver)
    except TimeoutError:
        return PageLook((), False, empty, empty, ())
    return PageLook(errors, True, before, after, steps, probed)


def main(argv: list[str]) -> int:
    look = look_at_page(Path(argv[0]))
    changed = float(np.abs(look.before.astype(int) - look.after.astype(int)).mean())
    print(f"ready: {look.ready}")
    print(f"console errors: {list(look.errors)}")
    print(f"canvas {look.before.shape}, pixel std {look.before.std():.1f}, change {changed:.2f}")
    print(f"steps: {list(look.steps)}")
    return 0 if look.ready and not look.errors else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
