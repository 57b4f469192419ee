//! SVG files written by the project's plot writers (plotters charts, the walker's animation
//! and gait strip), inlined into the page: the XML prolog dropped, the root `<svg>` given the
//! page's class so that it scales to the column (its `viewBox` keeps the aspect ratio).

use anyhow::{bail, Context, Result};
use std::path::Path;

/// The SVG text of `path`, ready to inline with the extra class `class` (besides `plot`).
pub fn inline_file(path: &Path, class: &str) -> Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the figure {}", path.display()))?;
    inline(&text, class).with_context(|| format!("figure {}", path.display()))
}

/// `svg` (a whole SVG document) as an inline element with the classes `plot` and `class`.
pub fn inline(svg: &str, class: &str) -> Result<String> {
    let Some(start) = svg.find("<svg") else {
        bail!("no <svg> element");
    };
    let body = &svg[start..];
    let Some(end) = body.find('>') else {
        bail!("unterminated <svg> tag");
    };
    let tag = &body[..end];
    if tag.contains("class=") {
        bail!("the root <svg> already has a class");
    }
    let view_box = tag.contains("viewBox=");
    let mut out = String::with_capacity(body.len() + 64);
    out.push_str("<svg class=\"plot ");
    out.push_str(class);
    out.push_str("\" role=\"img\"");
    if !view_box {
        // Plotters' charts carry width and height only: derive the viewBox from them.
        if let (Some(w), Some(h)) = (attribute(tag, "width"), attribute(tag, "height")) {
            out.push_str(&format!(" viewBox=\"0 0 {w} {h}\""));
        }
    }
    out.push_str(&tag[4..]);
    out.push_str(&body[end..]);
    Ok(out.trim_end().to_string())
}

/// The value of `name="…"` in a tag.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let len = tag[i..].find('"')?;
    Some(&tag[i..i + len])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_the_prolog_and_adds_class_and_view_box() {
        let s = inline(
            "<?xml version=\"1.0\"?>\n<svg width=\"800\" height=\"500\" xmlns=\"http://www.w3.org/2000/svg\"><rect/></svg>\n",
            "sweep",
        )
        .unwrap();
        assert!(s.starts_with(
            "<svg class=\"plot sweep\" role=\"img\" viewBox=\"0 0 800 500\" width=\"800\""
        ));
        assert!(s.ends_with("<rect/></svg>"));
    }

    #[test]
    fn keeps_an_existing_view_box() {
        let s = inline("<svg viewBox=\"0 0 10 20\" width=\"10\"></svg>", "a").unwrap();
        assert_eq!(s.matches("viewBox").count(), 1);
    }

    #[test]
    fn rejects_what_is_not_svg() {
        assert!(inline("<html></html>", "a").is_err());
        assert!(inline("<svg class=\"x\"></svg>", "a").is_err());
    }
}
