"""Reading viewer pages back with Python's own HTML parser (independent of the Rust
escaping under test): the iframes of a notebook output, the data object of a page."""

import base64
import json
from html.parser import HTMLParser

import numpy as np

DATA_OPEN = '<script type="application/json" id="dexspace-data">'


class _Iframes(HTMLParser):
    def __init__(self):
        super().__init__()
        self.frames = []

    def handle_starttag(self, tag, attrs):
        if tag == "iframe":
            self.frames.append(dict(attrs))


def iframes(html: str) -> list:
    """The attributes of every `<iframe>` in `html`, values unescaped by the parser."""
    parser = _Iframes()
    parser.feed(html)
    parser.close()
    return parser.frames


def payload(page: str) -> dict:
    """The viewer's data object (the JSON in `<script id="dexspace-data">`)."""
    assert page.count(DATA_OPEN) == 1, "one data script"
    text = page.split(DATA_OPEN, 1)[1].split("</script>", 1)[0]
    return json.loads(text)


def floats(b64: str) -> np.ndarray:
    """A base64 array of little-endian float32 values, as the page stores them."""
    return np.frombuffer(base64.b64decode(b64), dtype="<f4")


def title(page: str) -> str:
    return page.split("<title>", 1)[1].split("</title>", 1)[0]
