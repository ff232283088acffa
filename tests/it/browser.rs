//! Opens each committed report, redrawn from its results.json, in a real headless browser
//! (Debian's chromium): the page loads without errors and every figure is displayed. Then prints each report to PDF as a reader
//! would (A4, print media) and checks the print: A4 pages, every figure on them and whole on
//! one page, and no text, figure text included, below 8 pt.
//!
//! Needs chromium and poppler's `pdftotext` and `pdfinfo` (`.ci/run` installs both). Without
//! them the test says so and passes, unless `BAUV_REQUIRE_BROWSER` is set, as CI sets it, in
//! which case a missing browser or PDF tool fails.
use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BAUV_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .iter()
    .map(PathBuf::from)
    .find(|p| p.exists())
}

/// A poppler tool (`pdftotext`, `pdfinfo`), from `BAUV_POPPLER` (the folder holding them)
/// or the system's.
fn poppler(tool: &str) -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("BAUV_POPPLER") {
        return Some(Path::new(&dir).join(tool));
    }
    ["/usr/bin", "/usr/local/bin"]
        .iter()
        .map(|d| Path::new(d).join(tool))
        .find(|p| p.exists())
}

/// The browser and the PDF tools, or `None` (after saying why) when the test must be skipped.
fn tools() -> Option<(PathBuf, PathBuf, PathBuf)> {
    let found = (chromium(), poppler("pdftotext"), poppler("pdfinfo"));
    match found {
        (Some(b), Some(t), Some(i)) => Some((b, t, i)),
        (b, t, i) => {
            let missing: Vec<&str> = [
                ("chromium", b.is_none()),
                ("pdftotext", t.is_none()),
                ("pdfinfo", i.is_none()),
            ]
            .iter()
            .filter(|(_, m)| *m)
            .map(|(n, _)| *n)
            .collect();
            assert!(
                std::env::var_os("BAUV_REQUIRE_BROWSER").is_none(),
                "BAUV_REQUIRE_BROWSER is set but {} not found",
                missing.join(", ")
            );
            eprintln!(
                "skipped: no {} (set BAUV_CHROMIUM / BAUV_POPPLER or install Debian's chromium and poppler-utils)",
                missing.join(", ")
            );
            None
        }
    }
}

/// Chromium's flags for a quiet, offline headless run.
const HEADLESS: [&str; 10] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--allow-file-access-from-files",
    "--virtual-time-budget=15000",
];

/// Smallest text a printed page may hold \[pt\].
const MIN_PRINT_PT: f64 = 8.0;

/// Font sizes are rounded to device units on the way to the PDF: text set at exactly 8 pt
/// measures 7.997 pt. Sizes are compared with this relative tolerance.
const SIZE_TOLERANCE: f64 = 0.005;

/// A4 in PostScript points, and how far chromium's page box may be from it (it writes
/// 594.96 × 841.92).
const A4_PT: (f64, f64) = (595.276, 841.890);
const A4_SLACK_PT: f64 = 1.0;

/// Prints `html` to `pdf` with chromium's print media (A4 from the page's `@page` rule).
fn print_to_pdf(browser: &Path, html: &Path, profile: &Path, pdf: &Path) {
    let output = Command::new("timeout")
        .arg("180")
        .arg(browser)
        .args(HEADLESS)
        .arg("--no-pdf-header-footer")
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--print-to-pdf={}", pdf.display()))
        .arg(format!("file://{}", html.display()))
        .output()
        .expect("run chromium");
    assert!(
        output.status.success() && pdf.exists(),
        "chromium could not print {}: {}",
        html.display(),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// One word of a printed page, with the height of its box \[pt\].
#[derive(Debug, Clone)]
struct Word {
    page: usize,
    height: f64,
    width: f64,
    text: String,
}

/// The pages (width, height in pt) and words of a PDF in content-stream order, from
/// `pdftotext -raw -bbox`: a figure's texts appear in the order its SVG draws them, together.
fn pdf_words(pdftotext: &Path, pdf: &Path) -> (Vec<(f64, f64)>, Vec<Word>) {
    let out = Command::new(pdftotext)
        .args(["-raw", "-bbox"])
        .arg(pdf)
        .arg("-")
        .output()
        .expect("run pdftotext");
    assert!(out.status.success(), "pdftotext -bbox failed");
    let xml = String::from_utf8_lossy(&out.stdout);
    let num = |tag: &str, name: &str| -> f64 {
        attribute(tag, name)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in {tag}"))
    };
    let (mut pages, mut words) = (Vec::new(), Vec::new());
    for line in xml.lines().map(str::trim) {
        if line.starts_with("<page ") {
            pages.push((num(line, "width"), num(line, "height")));
        } else if line.starts_with("<word ") {
            let text = line[line.find('>').unwrap() + 1..line.rfind("</word>").unwrap()]
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&quot;", "\"")
                .replace("&apos;", "'")
                .replace("&amp;", "&");
            words.push(Word {
                page: pages.len(),
                height: num(line, "yMax") - num(line, "yMin"),
                width: num(line, "xMax") - num(line, "xMin"),
                text,
            });
        }
    }
    (pages, words)
}

/// The word-box height of a font size: (ascent + descent) / em of the font chromium prints
/// sans-serif text in, measured on a page with 10 pt text in the figures' font family.
fn line_height_factor(browser: &Path, pdftotext: &Path, dir: &Path) -> f64 {
    let page = dir.join("calibrate.html");
    std::fs::write(
        &page,
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><style>@page { size: A4; margin: 15mm; }\
         body { margin: 0; font-family: sans-serif; }</style></head>\
         <body><p style=\"font-size: 10pt\">Calibration text at ten points</p></body></html>",
    )
    .unwrap();
    let pdf = dir.join("calibrate.pdf");
    print_to_pdf(browser, &page, &dir.join("profile-calibrate"), &pdf);
    let (_, words) = pdf_words(pdftotext, &pdf);
    assert_eq!(words.len(), 5, "{words:?}");
    let h = words[0].height;
    assert!(
        words.iter().all(|w| (w.height - h).abs() < 1e-6),
        "{words:?}"
    );
    let factor = h / 10.0;
    // Liberation Sans (chromium's sans-serif here) is 1.117; DejaVu Sans 1.164.
    assert!(
        (1.05..1.25).contains(&factor),
        "line-height factor {factor}"
    );
    factor
}

/// The words printed below [`MIN_PRINT_PT`], as "page N: 5.8 pt "word" (figure text:
/// file.svg)", with each word's font size and the figure it belongs to.
fn small_words(words: &[Word], size: &[f64], owner: &[Option<&str>]) -> Vec<String> {
    let min = MIN_PRINT_PT * (1.0 - SIZE_TOLERANCE);
    words
        .iter()
        .zip(size)
        .zip(owner)
        .filter(|((_, pt), _)| **pt < min)
        .map(|((w, pt), o)| {
            format!(
                "page {}: {pt:.2} pt {:?} ({})",
                w.page,
                w.text,
                o.map_or("page text".to_string(), |f| format!("figure text: {f}"))
            )
        })
        .collect()
}

/// One text an SVG figure draws, whitespace removed, and whether it is rotated (a vertical
/// axis label, whose font height is its box's width on the page).
#[derive(Debug, Clone)]
struct SvgText {
    text: String,
    rotated: bool,
}

/// The texts an SVG figure draws inside its canvas, in drawing order (text placed beyond the
/// canvas edge is not on the page).
fn svg_texts(svg: &str) -> Vec<SvgText> {
    let size = |name: &str| -> f64 {
        let head = &svg[..svg.find('>').unwrap()];
        attribute(head, name).unwrap().parse().unwrap()
    };
    let (w, h) = (size("width"), size("height"));
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let tag = &rest[..rest.find('>').unwrap()];
        let end = rest.find("</text>").unwrap();
        let body = &rest[tag.len() + 1..end];
        let coord = |n: &str| attribute(tag, n).and_then(|v| v.parse::<f64>().ok());
        let inside = match (coord("x"), coord("y")) {
            (Some(x), Some(y)) => {
                let anchor = attribute(tag, "text-anchor").unwrap_or_default();
                let x_in = if anchor == "end" { x > 0.0 } else { x < w };
                x_in && (0.0..h).contains(&y)
            }
            _ => true,
        };
        let text: String = body
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&#39;", "'")
            .replace("&apos;", "'")
            .replace("&amp;", "&")
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        if inside && !text.is_empty() {
            out.push(SvgText {
                text,
                rotated: tag.contains("rotate("),
            });
        }
        rest = &rest[end..];
    }
    out
}

/// Where `texts` occur in `stream` in order: the start of each, in the shortest stretch that
/// ends where the first in-order match ends; `Err` with the first text not found.
fn positions(stream: &str, texts: &[SvgText]) -> Result<Vec<usize>, String> {
    let mut end = 0;
    for t in texts {
        match stream[end..].find(t.text.as_str()) {
            Some(i) => end += i + t.text.len(),
            None => return Err(t.text.clone()),
        }
    }
    let mut at = vec![0; texts.len()];
    let mut start = end;
    for (i, t) in texts.iter().enumerate().rev() {
        start = stream[..start]
            .rfind(t.text.as_str())
            .expect("found forwards");
        at[i] = start;
    }
    Ok(at)
}

/// What a print of a page shows.
struct Printed {
    pages: usize,
    /// The smallest printed text \[pt\].
    smallest_pt: f64,
    /// Words below [`MIN_PRINT_PT`], with page and size.
    small: Vec<String>,
    /// SVG files in the folder with text below [`MIN_PRINT_PT`].
    small_figures: Vec<String>,
    /// SVG files in the folder not found in the print.
    missing: Vec<String>,
    /// SVG files printed across a page break.
    split: Vec<String>,
    /// The first page each SVG file is printed on.
    pages_of: Vec<(String, usize)>,
    /// SVG files in the folder.
    figures: usize,
    words: usize,
    factor: f64,
}

/// Prints `dir/index.html` to PDF and reads the print back: the pages must be A4; which of the
/// folder's SVG figures are missing or broken across pages, and which words are below 8 pt.
fn inspect_print(
    (browser, pdftotext, pdfinfo): (&Path, &Path, &Path),
    dir: &Path,
    work: &Path,
) -> Printed {
    let factor = line_height_factor(browser, pdftotext, work);
    let pdf = work.join("print.pdf");
    print_to_pdf(
        browser,
        &dir.join("index.html"),
        &work.join("profile-print"),
        &pdf,
    );
    let info = Command::new(pdfinfo)
        .arg(&pdf)
        .output()
        .expect("run pdfinfo");
    let info = String::from_utf8_lossy(&info.stdout);
    let size_line = info
        .lines()
        .find(|l| l.starts_with("Page size:"))
        .expect("pdfinfo gives the page size");
    assert!(size_line.contains("(A4)"), "{size_line}");
    let (pages, words) = pdf_words(pdftotext, &pdf);
    let count: usize = info
        .lines()
        .find_map(|l| l.strip_prefix("Pages:"))
        .and_then(|n| n.trim().parse().ok())
        .expect("pdfinfo gives the page count");
    assert_eq!(pages.len(), count);
    for (i, (w, h)) in pages.iter().enumerate() {
        assert!(
            (w - A4_PT.0).abs() < A4_SLACK_PT && (h - A4_PT.1).abs() < A4_SLACK_PT,
            "page {} is {w} × {h} pt, not A4",
            i + 1
        );
    }
    // A figure is in the print when its texts appear, in its drawing order, in the PDF's
    // stream; the words of that stretch are its text.
    let mut svgs: Vec<(String, Vec<SvgText>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .map(|p| {
            let texts = svg_texts(&std::fs::read_to_string(&p).unwrap());
            (p.file_name().unwrap().to_string_lossy().into_owned(), texts)
        })
        .collect();
    svgs.sort_by(|a, b| a.0.cmp(&b.0));
    let mut stream = String::new();
    let mut offsets = Vec::new();
    for w in &words {
        offsets.push(stream.len());
        stream.extend(w.text.chars().filter(|c| !c.is_whitespace()));
    }
    let mut owner: Vec<Option<&str>> = vec![None; words.len()];
    // A word's font size: its box height, or for a rotated figure text its box width, over
    // the font's line-height factor.
    let mut size: Vec<f64> = words.iter().map(|w| w.height / factor).collect();
    let mut missing = Vec::new();
    for (f, texts) in &svgs {
        assert!(!texts.is_empty(), "{f} draws no text to find it by");
        match positions(&stream, texts) {
            Ok(at) => {
                let span = at[0]..at[at.len() - 1] + texts[texts.len() - 1].text.len();
                for (i, &o) in offsets.iter().enumerate() {
                    if span.contains(&o) {
                        owner[i] = Some(f.as_str());
                    }
                }
                for (t, &p) in texts.iter().zip(&at).filter(|(t, _)| t.rotated) {
                    for (i, &o) in offsets.iter().enumerate() {
                        if (p..p + t.text.len()).contains(&o) {
                            size[i] = words[i].width / factor;
                        }
                    }
                }
            }
            Err(t) => missing.push(format!("{f} (from {t:?} on)")),
        }
    }
    // A figure is kept whole on one page.
    let split: Vec<String> = svgs
        .iter()
        .filter_map(|(f, _)| {
            let mut pages: Vec<usize> = words
                .iter()
                .zip(&owner)
                .filter(|(_, o)| **o == Some(f.as_str()))
                .map(|(w, _)| w.page)
                .collect();
            pages.dedup();
            (pages.len() > 1).then(|| format!("{f} (pages {pages:?})"))
        })
        .collect();
    let pages_of: Vec<(String, usize)> = svgs
        .iter()
        .filter_map(|(f, _)| {
            words
                .iter()
                .zip(&owner)
                .find(|(_, o)| **o == Some(f.as_str()))
                .map(|(w, _)| (f.clone(), w.page))
        })
        .collect();
    let small = small_words(&words, &size, &owner);
    let small_figures: Vec<String> = svgs
        .iter()
        .filter_map(|(f, _)| {
            let least = size
                .iter()
                .zip(&owner)
                .filter(|(_, o)| **o == Some(f.as_str()))
                .map(|(pt, _)| *pt)
                .fold(f64::INFINITY, f64::min);
            (least < MIN_PRINT_PT * (1.0 - SIZE_TOLERANCE)).then(|| format!("{f} ({least:.2} pt)"))
        })
        .collect();
    Printed {
        pages: pages.len(),
        smallest_pt: size.iter().copied().fold(f64::INFINITY, f64::min),
        small,
        small_figures,
        missing,
        split,
        pages_of,
        figures: svgs.len(),
        words: words.len(),
        factor,
    }
}

/// Prints the report in `out` and checks the print: A4, every figure, no text below 8 pt.
fn check_print(tools: (&Path, &Path, &Path), out: &Path, work: &Path) {
    let p = inspect_print(tools, out, work);
    eprintln!(
        "{}: {} pages, {} words, smallest text {:.2} pt",
        out.display(),
        p.pages,
        p.words,
        p.smallest_pt
    );
    assert!(
        p.missing.is_empty(),
        "{} of {} figures are not in the print: {}",
        p.missing.len(),
        p.figures,
        p.missing.join("; ")
    );
    assert!(
        p.split.is_empty(),
        "figures broken across pages: {}",
        p.split.join("; ")
    );
    assert!(
        p.small.is_empty(),
        "{} of {} printed words are below {MIN_PRINT_PT} pt (smallest {:.2} pt; word-box height / {:.4}); \
         figures with text below {MIN_PRINT_PT} pt: {}; the words:\n{}",
        p.small.len(),
        p.words,
        p.smallest_pt,
        p.factor,
        if p.small_figures.is_empty() {
            "none".to_string()
        } else {
            p.small_figures.join(", ")
        },
        {
            // The page's own text first: that is the stylesheet's to fix.
            let (page, figure): (Vec<&String>, Vec<&String>) =
                p.small.iter().partition(|s| s.ends_with("(page text)"));
            page.iter()
                .take(80)
                .chain(figure.iter().take(40))
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("\n")
        }
    );
    // A case's Bode and Nyquist figures share a page.
    let page = |f: &str| p.pages_of.iter().find(|(g, _)| g == f).map(|(_, n)| *n);
    let apart: Vec<String> = p
        .pages_of
        .iter()
        .filter_map(|(f, n)| {
            let nyquist = f
                .strip_suffix("-bode.svg")
                .map(|c| format!("{c}-nyquist.svg"))?;
            let m = page(&nyquist)?;
            (m != *n).then(|| format!("{f} on page {n}, {nyquist} on page {m}"))
        })
        .collect();
    assert!(
        apart.is_empty(),
        "{}: Bode and Nyquist apart: {apart:?}",
        out.display()
    );
}

/// The measure itself, on a hand-made page: 10 pt text reads 10 pt, a figure like the
/// reports' (1200 px wide, 13.7 px text, printed 680 px wide) reads 5.8 pt and is named, a
/// figure whose text follows the print rule (font_px × 680 / width × 0.75 ≥ 8) passes, rotated
/// text included, and a figure left off the page is missing.
#[test]
fn print_check_measures_text_and_finds_figures() {
    let Some((browser, pdftotext, pdfinfo)) = tools() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("page");
    std::fs::create_dir(&page).unwrap();
    let svg = |text: &str, px: f64| {
        format!(
            "<svg width=\"1200\" height=\"300\" viewBox=\"0 0 1200 300\" xmlns=\"http://www.w3.org/2000/svg\">\
             <text x=\"600\" y=\"20\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"{px}\">{text}</text>\
             <text x=\"20\" y=\"150\" font-family=\"sans-serif\" font-size=\"{px}\">{text} axis</text>\
             <text x=\"300\" y=\"150\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"{px}\" \
             transform=\"rotate(270, 300, 150)\">f</text></svg>"
        )
    };
    // Today's figure text, and the rule's smallest text for a 1200-px figure.
    let rule_px = 8.0 / 0.75 * 1200.0 / 680.0;
    for (file, text, px) in [
        ("today.svg", "Heading today", 13.709677419354838),
        ("rule.svg", "Heading rule", rule_px),
        ("absent.svg", "Never shown", 20.0),
    ] {
        std::fs::write(page.join(file), svg(text, px)).unwrap();
    }
    std::fs::write(
        page.join("index.html"),
        "<!DOCTYPE html><html><head><meta charset=\"utf-8\"><style>\
         @page { size: A4; margin: 15mm; } body { margin: 0; font-family: sans-serif; font-size: 10pt; }\
         figure { margin: 0; } figure img { width: 100%; }</style></head><body>\
         <p>Body text at ten points</p>\
         <figure><img src=\"today.svg\" alt=\"today\"></figure>\
         <figure><img src=\"rule.svg\" alt=\"rule\"></figure></body></html>",
    )
    .unwrap();
    let p = inspect_print((&browser, &pdftotext, &pdfinfo), &page, dir.path());
    assert_eq!(p.pages, 1);
    assert!(p.split.is_empty(), "{:?}", p.split);
    assert_eq!(p.missing.len(), 1, "{:?}", p.missing);
    assert!(p.missing[0].starts_with("absent.svg"), "{:?}", p.missing);
    assert_eq!(p.small_figures.len(), 1, "{:?}", p.small);
    assert!(
        p.small_figures[0].starts_with("today.svg (5.8"),
        "{:?}",
        p.small_figures
    );
    let expected = 13.709677419354838 * 680.0 / 1200.0 * 0.75;
    assert!(
        (p.smallest_pt - expected).abs() < 0.1,
        "{} against {expected}",
        p.smallest_pt
    );
    // Every small word is the old figure's: body text and the rule's figure pass.
    // Two lines of two and three words, and a rotated "f", measured by its box width.
    assert_eq!(p.small.len(), 6, "{:?}", p.small);
    assert!(
        p.small.iter().all(|s| s.contains("today.svg")),
        "{:?}",
        p.small
    );
}

fn attribute(tag: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let start = tag.find(&key)? + key.len();
    Some(tag[start..start + tag[start..].find('"')?].to_string())
}

#[test]
fn paper_report_renders_every_figure_in_chromium() {
    check_report("paper");
}

#[test]
fn zero_atlas_renders_every_figure_in_chromium() {
    check_report("zero-atlas");
}

#[test]
fn robustness_report_renders_every_figure_in_chromium() {
    check_report("robustness");
}

#[test]
fn robust_tuning_report_renders_every_figure_in_chromium() {
    check_report("robust-tuning");
}

#[test]
fn output_feedback_report_renders_every_figure_in_chromium() {
    check_report("output-feedback");
}

/// The committed report `name`, redrawn by the binary from its results.json into a folder of
/// the test's own (CI requires the committed reports to equal a fresh `bauv report` byte for
/// byte, so this is the page a user opens), opened on screen and in print.
fn check_report(name: &str) {
    let Some((browser, pdftotext, pdfinfo)) = tools() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let committed = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("reports")
        .join(name);
    let status = common::bauv_command(&[
        "redraw",
        committed.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .status()
    .unwrap();
    assert!(status.success());
    let svgs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    let profile = dir.path().join("profile");
    let url = format!("file://{}", out.join("index.html").display());
    let output = Command::new("timeout")
        .arg("120")
        .arg(&browser)
        .args(HEADLESS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .expect("run chromium");
    assert!(
        output.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let dom = String::from_utf8_lossy(&output.stdout);
    let body = dom
        .find("<body")
        .map(|i| &dom[i..i + dom[i..].find('>').unwrap()])
        .expect("a <body> in the rendered page");
    assert_eq!(
        attribute(body, "data-page-error"),
        None,
        "page error: {body}"
    );
    let expected: usize = attribute(body, "data-figures-expected")
        .unwrap()
        .parse()
        .unwrap();
    let total: usize = attribute(body, "data-figures-total")
        .expect("the load handler ran")
        .parse()
        .unwrap();
    let loaded: usize = attribute(body, "data-figures-loaded")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(expected, svgs, "figures on the page vs SVG files");
    assert_eq!(total, expected, "{body}");
    assert_eq!(
        loaded, expected,
        "{} of {expected} figures displayed",
        loaded
    );
    check_print((&browser, &pdftotext, &pdfinfo), &out, dir.path());
}
