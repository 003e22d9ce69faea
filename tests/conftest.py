import os
import shutil
import subprocess

import pytest

import adcskit  # noqa: F401  (enables float64 in JAX)


@pytest.fixture
def chromium_dom():
    """open(path) -> (DOM after load, console lines): the page in headless Debian Chromium.

    Skips where Chromium is absent unless ADCSKIT_REQUIRE_CHROMIUM is set (as .ci/run does,
    after installing it), so that CI cannot pass without rendering the reports."""
    if shutil.which("chromium") is None:
        if os.environ.get("ADCSKIT_REQUIRE_CHROMIUM"):
            pytest.fail("chromium is required (ADCSKIT_REQUIRE_CHROMIUM) but not installed")
        pytest.skip("Debian chromium not installed (.ci/run installs it)")

    def open_page(path):
        proc = subprocess.run(
            ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr",
             "--v=0", "--virtual-time-budget=5000", "--dump-dom", path.as_uri()],
            capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr[-2000:]
        return proc.stdout, [line for line in proc.stderr.splitlines() if "CONSOLE" in line]

    return open_page
