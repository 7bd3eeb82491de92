"""A MkDocs hook: the search covers the site's pages, not the report's tables.

``python -m baselines.study report`` writes every table of its report twice, inside
``report.md`` and as a Markdown file of its own beside the CSV (``docs/study/*.md``,
``docs/reduced_study/*.md``). Those files stay pages (the report links to some), but out
of the search index, where they would repeat every result of the report.
"""

from __future__ import annotations

REPORT_FOLDERS = ("study/", "reduced_study/")


def on_page_markdown(markdown: str, page, config, files) -> str:
    path = page.file.src_uri
    if path.startswith(REPORT_FOLDERS) and not path.endswith("/report.md"):
        page.meta["search"] = {"exclude": True}
    return markdown
