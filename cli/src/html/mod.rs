//! The teaching page of `empc html`: one self-contained HTML file that shows
//! a 2D partition and lets a student walk the OASS homotopy across it.
//!
//! The Rust side only gathers data; all geometry the page shows (polygons
//! clipped from the H-representations, point location, the facet crossings
//! of a straight segment `theta(tau) = theta0 + tau (theta1 - theta0)`, the
//! region laws `z = K theta + k`, `lambda_A = L theta + l`) is computed in
//! the browser from the embedded `empc-partition-v1` document, so the page is
//! an independent reading of the exported partition. What only Rust can
//! supply is embedded beside it: the region colours (greedy colouring of the
//! adjacency graph), each saved trace with the verifier's verdict
//! (`empc_verify::check_trace` against Clarabel), and the OASS change counts
//! per sample interval of the real-time variant (Zou, Lu and Li, Section
//! 3.2: the path cut into n_s equal sub-paths, solved one per interval).
//!
//! The data sit in `<script type="application/json" id="empc-data">`, with
//! every `<` written as `\u003c` so that no text in a problem's description
//! can end the script element. A Content-Security-Policy meta tag forbids
//! every fetch (`default-src 'none'`), so the page cannot touch the network.

pub mod colors;
pub mod data;

pub use data::PageData;

const STYLE: &str = include_str!("assets/style.css");
const GEOMETRY_JS: &str = include_str!("assets/geometry.js");
const WORDS_JS: &str = include_str!("assets/words.js");
const DRAW_JS: &str = include_str!("assets/draw.js");
const PAGE_JS: &str = include_str!("assets/page.js");
const BODY: &str = include_str!("assets/body.html");

/// The policy of the page: inline scripts and styles only, no fetch of any
/// kind (images only as data: URLs).
pub const CONTENT_SECURITY_POLICY: &str =
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:";

/// Escapes text for HTML element content and attribute values.
pub fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// JSON text that is safe inside a `<script>` element: `<` becomes the
/// JSON escape `\u003c` (still the same JSON value), so neither `</script>`
/// nor `<!--` can appear.
pub fn script_safe_json(value: &serde_json::Value) -> String {
    serde_json::to_string(value)
        .expect("page data are finite")
        .replace('<', "\\u003c")
}

/// The whole page.
pub fn render(data: &PageData) -> String {
    let title = escape_html(&data.title);
    let json = script_safe_json(&data.to_value());
    let body = BODY.replace("{{TITLE}}", &title);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"{CONTENT_SECURITY_POLICY}\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n{body}\n\
         <script type=\"application/json\" id=\"empc-data\">{json}</script>\n\
         <script>\n{GEOMETRY_JS}</script>\n<script>\n{WORDS_JS}</script>\n\
         <script>\n{DRAW_JS}</script>\n<script>\n{PAGE_JS}</script>\n</body>\n</html>\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_cannot_close_the_script_element() {
        let v = serde_json::json!({"description": "a </script><script>alert(1)</script> <!-- b"});
        let text = script_safe_json(&v);
        assert!(!text.contains('<'), "{text}");
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
    }

    #[test]
    fn html_escaping_covers_markup_and_quotes() {
        assert_eq!(
            escape_html(r#"<a href="x">'&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
    }
}
