"""What the page does, in plain Python: no trame, aiohttp or wslink (tested without a browser)."""
