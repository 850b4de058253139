"""Helpers to drive the annotation page in Debian's headless chromium (tests and benchmarks)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
# Without the networking flags chromium keeps dialing Google's hosts, which this sandbox refuses.
CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1400,900",
]
ROOT = Path(__file__).resolve().parents[1]


def chromium() -> webdriver.Chrome:
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).is_file()]
    if missing:
        raise RuntimeError(
            f"{missing} not installed: run scripts/setup_browser.sh (Debian's chromium, "
            "chromium-driver); scripts/test.sh does"
        )
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


class AnnotateServer:
    """`pacts annotate ... --port 0` in its own process; `url` once it listens."""

    def __init__(self, *args: str | Path, cwd: Path | None = None) -> None:
        self.command = [sys.executable, "-P", "-m", "pacts_core.cli", "annotate", *map(str, args)]
        self.cwd = cwd
        self.process: subprocess.Popen | None = None
        self.url = ""
        self.output: list[str] = []

    def __enter__(self) -> AnnotateServer:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.process = subprocess.Popen(
            [*self.command, "--port", "0"],
            cwd=self.cwd or ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            if not line:
                break
            self.output.append(line)
            found = re.search(r"http://127\.0\.0\.1:\d+/", line)
            if found:
                self.url = found.group(0)
                return self
        self.__exit__(None, None, None)
        raise RuntimeError("pacts annotate did not print its URL:\n" + "".join(self.output))

    def __exit__(self, *exc) -> None:
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)  # what Ctrl-C sends
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process and self.process.stdout:
            self.output.extend(self.process.stdout.readlines())
            self.process.stdout.close()


def open_page(driver: webdriver.Chrome, url: str, timeout_s: float = 30.0) -> str:
    """Load the page and wait for its first paint; returns body[data-ready] ('1' or 'error')."""
    driver.get(url)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready = driver.find_element(By.TAG_NAME, "body").get_attribute("data-ready")
        if ready:
            return ready
        time.sleep(0.05)
    raise TimeoutError(f"{url} did not finish its first paint in {timeout_s} s")


def wait_for(condition, timeout_s: float = 15.0, what: str = "condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise TimeoutError(f"timed out waiting for {what}")
