"""``report.html``: the report as one self-contained page a person opens in any browser.

The page is ``report.md`` rendered by Python-Markdown (tables included), with every figure embedded as a
``data:`` URI, so the file can be mailed or attached to a ticket on its own. The verdict comes first and
carries its status (degraded, inconclusive, healthy) in colour; there is no script and nothing is fetched.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem; line-height: 1.45;
       color: #1d1d1f; }
.verdict { padding: 0.8rem 1rem; border-left: 0.4rem solid; border-radius: 0.3rem; font-size: 1.05rem; }
.degraded { background: #fdecea; border-color: #c62828; }
.inconclusive { background: #fff7e0; border-color: #e0a000; }
.healthy { background: #e8f5e9; border-color: #2e7d32; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.92rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
img { max-width: 100%; height: auto; display: block; margin: 1rem 0 0.3rem; }
code { background: #f4f4f4; padding: 0 0.2rem; }
"""


def report_html(markdown_text: str, folder: Path, figures: tuple[tuple[str, str], ...], status: str, title: str) -> str:
    """The page for ``markdown_text`` (``report.md``), its figures read from ``folder`` and embedded.

    The verdict paragraph (the first one, starting ``**Verdict.**``) gets the ``status`` class."""
    import markdown

    text = markdown_text
    for name, _ in figures:
        data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
        text = text.replace(f"]({name})", f"](data:image/png;base64,{data})")
    body = markdown.markdown(text, extensions=["tables"], output_format="html")
    body = body.replace("<p><strong>Verdict.</strong>", f'<p class="verdict {status}"><strong>Verdict.</strong>', 1)
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )
