"""A report's index.md as one self-contained web page, index.html: the figures embedded (base64 PNG),
the tables and lists as HTML, no stylesheet or script from the network, so any browser opens it from
a disk, a mail or an archive. It converts the Markdown the report writes (headings, paragraphs,
lists, pipe tables, images, `code` and **bold**), not Markdown at large.

The page marks on its <body> how many of its figures the browser decoded (data-figures-loaded,
data-figures), so a headless browser can check that every figure loaded.
"""
import base64
import html
import os
import re

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #ccc; } h3 { font-size: 1.1em; }
table { border-collapse: collapse; margin: 1em 0; } th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }
th { background: #f0f0f0; } code { background: #f4f4f4; padding: 0 0.2em; } img { max-width: 100%; height: auto; }
"""
_SCRIPT = """
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.body.setAttribute("data-figures-loaded", String(ok));
});
"""


def _inline(text):
    t = html.escape(text, quote=False)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    t = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", t)
    return t


def _image(alt, name, folder):
    path = os.path.join(folder, name)
    if not os.path.isfile(path):  # counted as a figure, never loaded: the page says so, a browser check sees it
        return f'<p class="missing"><b>Figure missing:</b> {html.escape(name)} ({html.escape(alt)})</p>'
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode()
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"></figure>'


def _row(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_to_html(md, folder):
    """The page of a report's Markdown, its images read from `folder`; returns (html, figures)."""
    out, figures, para = [], 0, []
    lines = md.split("\n")
    i = 0

    def flush():
        if para:
            out.append("<p>" + _inline(" ".join(para)) + "</p>")
            para.clear()
    while i < len(lines):
        line = lines[i]
        m_img = re.fullmatch(r"!\[([^\]]*)\]\(([^)]+)\)", line.strip())
        if not line.strip():
            flush()
        elif line.startswith("#"):
            flush()
            level = min(len(line) - len(line.lstrip("#")), 6)
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif m_img:
            flush()
            out.append(_image(m_img.group(1), m_img.group(2), folder))
            figures += 1
        elif line.startswith("|") and i + 1 < len(lines) and re.fullmatch(r"\|[-|: ]+\|?", lines[i + 1].strip()):
            flush()
            head = _row(line)
            out.append("<table><thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr></thead><tbody>")
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                out.append("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in _row(lines[i])) + "</tr>")
                i += 1
            out.append("</tbody></table>")
            continue
        elif line.startswith("- "):
            flush()
            out.append("<ul>")
            while i < len(lines) and lines[i].startswith("- "):
                out.append(f"<li>{_inline(lines[i][2:])}</li>")
                i += 1
            out.append("</ul>")
            continue
        else:
            para.append(line.strip())
        i += 1
    flush()
    return "\n".join(out), figures


def write_html(folder, md_name="index.md", html_name="index.html"):
    """Writes folder/index.html from folder/index.md and the figures beside it; returns its path."""
    with open(os.path.join(folder, md_name), encoding="utf-8") as f:
        md = f.read()
    body, figures = markdown_to_html(md, folder)
    first = next((ln.lstrip("# ").strip() for ln in md.split("\n") if ln.startswith("# ")), "ftcmc report")
    page = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(first)}</title>'
            f"<style>{_STYLE}</style><script>{_SCRIPT}</script></head>\n"
            f'<body data-figures="{figures}" data-figures-loaded="0">\n{body}\n</body></html>\n')
    path = os.path.join(folder, html_name)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(page)
    os.replace(tmp, path)
    return path
