"""report.html of the quick study: self-contained, captioned, no 'None' shown."""

import re


def test_report_embeds_every_image(quick_report):
    text = quick_report.read_text()
    srcs = re.findall(r'<img src="([^"]*)"', text)
    assert len(srcs) >= 8
    assert all(s.startswith("data:image/png;base64,") for s in srcs)
    # no link out of the page (the inlined plotly.js is code, not a link)
    page = re.sub(r"<script\b.*?</script>", "", text, flags=re.S)
    assert "href=" not in page.replace('href="#', "")
    assert not re.search(r'<script[^>]+src=', text)  # every script is inline


def test_every_figure_has_a_caption_that_is_not_a_file_name(quick_report):
    text = quick_report.read_text()
    figures = re.findall(r"<figure>(.*?)</figure>", text, flags=re.S)
    assert len(figures) >= 8
    for f in figures:
        caption = re.search(r"<figcaption>(.*?)</figcaption>", f, flags=re.S).group(1)
        words = re.sub(r"<[^>]+>", "", caption)
        assert len(words.split()) >= 15, words
        assert not re.search(r"\b(surface|parity|residuals|heatmaps)_?\w*\.png\b", words)


def test_missing_values_show_as_a_dash(quick_report):
    cells = re.findall(r"<td[^>]*>(.*?)</td>", quick_report.read_text())
    assert cells
    assert not [c for c in cells if c.strip() in ("None", "nan", "NaN", "–")]


def test_the_verdict_comes_first_and_the_coefficients_last_folded(quick_report):
    text = quick_report.read_text()
    sections = re.findall(r'<section id="([^"]+)"', text)
    assert sections[0] == "verdict"
    assert text.index('<section id="verdict"') < text.index('<nav id="contents"') \
        < text.index(f'<section id="{sections[1]}"')
    assert re.search(r"<h2>Verdict: <span class=\"\w+\">(pass|FAIL)</span></h2>", text)
    coefficients = text[text.index('<section id="coefficients"'):]
    assert coefficients.index("<details>") < coefficients.index("<h4>")
    for s in sections:
        assert f'href="#{s}"' in text


def test_no_dotted_key_or_repr_in_the_text(quick_report):
    page = re.sub(r"<(style|script)\b.*?</\1>", "", quick_report.read_text(), flags=re.S)
    words = re.sub(r"<[^>]+>", " ", page)
    for bad in (" · ", "{'", "[{", "delta_ec_j", "pitch_rate_t2_rad_s", "no_worse",
                "mean_improvement", "tipped_over", "cav_ns_mm"):
        assert bad not in words, bad
