"""The headless Chromium that the dashboard's screenshots, its benchmark and the browser tests
drive through Playwright: Debian's package (``.ci/install_tools.sh`` installs it), software
rendering, no first-run or background traffic."""

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ("--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--no-first-run")


def launch_chromium(playwright):
    """A headless Chromium browser from a started ``sync_playwright()``."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=list(CHROMIUM_ARGS))
