"""A MkDocs hook: the docstrings' Sphinx roles, read as plain code in the API reference.

The docstrings cross-reference with Sphinx roles (``:class:`~modbot_gym.env.ModBotEnv```,
``:meth:`parse <Body.parse>```), which mkdocstrings prints as they are written. In the
rendered HTML each becomes its code alone: no ``:class:`` before it, no ``~``, and of
``text <target>`` only the text.
"""

from __future__ import annotations

import re

ROLE = re.compile(
    r":(?:py:)?(?:attr|class|const|data|exc|func|meth|mod|obj|ref|doc):"
    r"<code>~?([^<]*?)(?: &lt;[^<]*?&gt;)?</code>"
)


def on_page_content(html: str, page, config, files) -> str:
    return ROLE.sub(r"<code>\1</code>", html)
