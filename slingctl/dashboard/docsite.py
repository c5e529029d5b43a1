"""The built documentation site, served by the dashboard under ``/docs/`` (the Teaching tab
links to its lessons).

The site is what the README's docs command builds into ``build/docs/html`` of a checkout; the
dashboard serves it from there on the same local address, so the link works offline and
without a second server. Without a built site, ``/docs/`` answers 404 with the command that
builds it.
"""

from __future__ import annotations

from pathlib import Path

from flask import Flask, abort, send_from_directory

from ..locate import CHECKOUT

#: The URL prefix of the site and of the Teaching tab's link to the lessons.
PREFIX = "/docs/"
LESSONS_PAGE = "lessons/index.html"
#: Where the README's docs command writes the site.
SITE = CHECKOUT / "build" / "docs" / "html"
BUILD_COMMAND = ("python -m pip install -e '.[docs]' && python -m sphinx -W --keep-going "
                 "-b html docs build/docs/html")


def register(server: Flask, site: Path = SITE) -> None:
    """Serve the files of `site` at ``/docs/<path>`` on `server` (a Dash app's Flask server).

    Parameters
    ----------
    server : flask.Flask
        The server to add the route to.
    site : pathlib.Path
        The built HTML site (its ``index.html`` at the top).
    """
    def page(path: str = "index.html"):
        if not (site / "index.html").is_file():
            return (f"The documentation is not built. In the checkout run: {BUILD_COMMAND}",
                    404, {"Content-Type": "text/plain; charset=utf-8"})
        if path.endswith("/"):
            path += "index.html"
        if not (site / path).is_file():
            abort(404)
        return send_from_directory(site, path)

    server.add_url_rule(PREFIX, "docsite_index", page)
    server.add_url_rule(PREFIX + "<path:path>", "docsite_page", page)
