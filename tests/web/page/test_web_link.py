"""The share link's copy button where the Clipboard API is missing: a class that reaches the
server as http://HOST:PORT is not a secure context, so the page copies by selecting the link."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.browser


def test_copy_link_falls_back_to_select_and_copy_without_the_clipboard_api(page, explorer_server):
    page.context.grant_permissions(["clipboard-read", "clipboard-write"],
                                   origin=explorer_server.url.rstrip("/"))
    page.evaluate("navigator.clipboard.writeText('')")
    # what an insecure context looks like to the page: no secure context, no navigator.clipboard
    page.evaluate("""() => { window.__clipboard = navigator.clipboard;
        Object.defineProperty(window, 'isSecureContext', {value: false, configurable: true});
        Object.defineProperty(Navigator.prototype, 'clipboard',
                              {get: () => undefined, configurable: true}); }""")
    assert page.evaluate("navigator.clipboard === undefined && !window.isSecureContext")
    page.locator("#copy-link").click()
    page.wait_for_function("() => document.getElementById('copy-link').dataset.copied === 'copied'")
    assert page.get_attribute("#copy-link", "aria-label") == "link copied"
    copied = page.evaluate("window.__clipboard.readText()")
    assert copied == page.locator("#share-link").input_value() and "?scene=" in copied
    page.wait_for_function("() => !document.getElementById('copy-link').dataset.copied")   # 1.5 s later
