//! The teaching page: one self-contained HTML file that shows a 2D
//! partition and lets a student walk the OASS homotopy across it (`empc
//! html` writes it, `empc.html` returns it in Python).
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
//!
//! [`build_page`] gathers the data (checking the plane and the traces),
//! [`render`] writes the page.

pub mod colors;
pub mod data;

pub use data::{PageData, TraceData, Verdict, View};

use empc::trace::Trace;
use empc::Tolerances;
use empc_regions::Partition;
use empc_verify::VerifyError;
use thiserror::Error;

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

/// Largest number of sample intervals the page starts with (it draws every
/// interval).
pub const MAX_NS: usize = 1_000;

/// What the page shows besides the partition.
#[derive(Debug, Clone, PartialEq)]
pub struct PageOptions {
    /// The page's title; None: from the problem's name.
    pub title: Option<String>,
    /// Sample intervals of the real-time variant the page starts with
    /// (1 = the plain OASS step), 1 to [`MAX_NS`].
    pub ns: usize,
    /// The plane to draw; None: the whole plane, which needs p = 2.
    pub view: Option<View>,
    pub tolerances: Tolerances,
}

impl Default for PageOptions {
    fn default() -> Self {
        Self {
            title: None,
            ns: 1,
            view: None,
            tolerances: Tolerances::default(),
        }
    }
}

/// Why a page cannot be built.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PageError {
    #[error("the partition has no regions")]
    NoRegions,
    /// `ns` out of range.
    #[error("ns: expected 1 to {MAX_NS} sample intervals, found {0}")]
    Ns(usize),
    /// The plane does not fit the parameter (wrong axes or point).
    #[error("{0}")]
    View(String),
    /// A trace's fixed coordinates differ from the plane's.
    #[error("{0}: the trace's path leaves the plane of the slice (its fixed coordinates differ from the slice point)")]
    OffPlane(String),
    /// A trace of another problem (wrong dimensions, bad taus).
    #[error("{name}: the trace does not fit the partition's problem: {source}")]
    TraceMismatch { name: String, source: VerifyError },
    /// The verifier could not run (Clarabel could not be set up).
    #[error("{name}: {source}")]
    Verify { name: String, source: VerifyError },
}

impl PageError {
    /// True when the input is at fault (not the verifier).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, PageError::Verify { .. })
    }
}

/// The plane a page draws: `view`, or the whole plane for p = 2; checks the
/// axes and the point against p.
pub fn check_view(view: Option<&View>, p: usize) -> Result<View, PageError> {
    let Some(view) = view else {
        if p == 2 {
            return Ok(View {
                axes: [0, 1],
                at: None,
            });
        }
        return Err(PageError::View(format!(
            "the parameter has p = {p} coordinates: the page draws a plane; choose two coordinates and a point to slice through"
        )));
    };
    let [i, j] = view.axes;
    if i == j || i >= p || j >= p {
        return Err(PageError::View(format!(
            "slice axes: two different coordinates below p = {p} (counted from 0), found ({i}, {j})"
        )));
    }
    match &view.at {
        Some(at) if at.len() != p => Err(PageError::View(format!(
            "slice point: {p} entries expected, found {}",
            at.len()
        ))),
        Some(at) if at.iter().any(|v| !v.is_finite()) => Err(PageError::View(
            "slice point: every entry must be finite".into(),
        )),
        None if p != 2 => Err(PageError::View(format!(
            "the parameter has p = {p} coordinates: a slice needs the point it goes through"
        ))),
        _ => Ok(view.clone()),
    }
}

/// The page's data: the partition, its colours, and per named trace the
/// verifier's verdict and the real-time variant's change counts. A trace
/// that fails verification is not an error: its verdict says so.
pub fn build_page(
    partition: &Partition,
    traces: Vec<(String, Trace)>,
    options: &PageOptions,
) -> Result<PageData, PageError> {
    let tol = &options.tolerances;
    let p = partition.problem.problem.p();
    let view = check_view(options.view.as_ref(), p)?;
    if !(1..=MAX_NS).contains(&options.ns) {
        return Err(PageError::Ns(options.ns));
    }
    if partition.regions.is_empty() {
        return Err(PageError::NoRegions);
    }
    let mut gathered = Vec::with_capacity(traces.len());
    for (name, trace) in traces {
        if trace.theta_from.len() == p
            && trace.theta_to.len() == p
            && !(view.contains(&trace.theta_from, tol) && view.contains(&trace.theta_to, tol))
        {
            return Err(PageError::OffPlane(name));
        }
        let entry =
            data::trace_data(partition, trace, &name, options.ns, tol).map_err(|e| match e {
                VerifyError::Problem(_) => PageError::TraceMismatch {
                    name: name.clone(),
                    source: e,
                },
                other => PageError::Verify {
                    name: name.clone(),
                    source: other,
                },
            })?;
        gathered.push(entry);
    }
    let title = options.title.clone().unwrap_or_else(|| {
        let name = &partition.problem.name;
        if name.is_empty() {
            "OASS across the critical regions".to_string()
        } else {
            format!("OASS across the critical regions of {name}")
        }
    });
    Ok(PageData {
        title,
        partition: partition.to_value(),
        colors: colors::region_colors(partition),
        ns: options.ns,
        traces: gathered,
        view,
        tolerances: data::PageTolerances::new(tol),
    })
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
    fn views_are_checked_against_p() {
        assert_eq!(check_view(None, 2).unwrap().axes, [0, 1]);
        assert!(matches!(check_view(None, 3), Err(PageError::View(_))));
        let v = |axes, at: Option<Vec<f64>>| View { axes, at };
        assert!(check_view(Some(&v([0, 2], Some(vec![1.0, 2.0, 3.0]))), 3).is_ok());
        for bad in [
            v([0, 0], Some(vec![1.0, 2.0, 3.0])),
            v([0, 3], Some(vec![1.0, 2.0, 3.0])),
            v([0, 1], Some(vec![1.0, 2.0])),
            v([0, 1], Some(vec![1.0, f64::NAN, 2.0])),
            v([0, 1], None),
        ] {
            assert!(
                matches!(check_view(Some(&bad), 3), Err(PageError::View(_))),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn html_escaping_covers_markup_and_quotes() {
        assert_eq!(
            escape_html(r#"<a href="x">'&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;"
        );
    }
}
