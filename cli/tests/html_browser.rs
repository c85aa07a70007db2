//! The page in a real browser: Debian's `chromium`, headless. The page is
//! opened with `#selftest`, which makes it step through the saved trace's
//! path by dispatching the same key events a reader presses (Home, then →
//! past the end) and write what it visited into a hidden element; the test
//! reads it back from `--dump-dom`. Asserted: one shape per region, the
//! crossings visited in order are the OASS trace's event rows (computed by
//! the online solver on the Rust side), no Content-Security-Policy
//! violation (the policy forbids every fetch, so any request would show up
//! as one) and no src/href attribute at all. A copy of the page with an
//! injected remote image shows that a request is caught. The same checks
//! run on a slice of a p = 3 partition, whose drawn regions are those whose
//! section by the plane has an interior (computed here with the regions
//! crate's Chebyshev ball). Two clicks (mouse events at two region centres)
//! make a path whose crossings must match the online solver's run on the
//! same path; a trace opened in the page (through its file loader) is
//! stepped the same way and marked unverified. A screenshot is written for
//! people to look at.
//!
//! Skipped, with a message, when no chromium is installed (set
//! `EMPC_CHROMIUM` to use another binary).

mod html_common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use empc::trace::TraceEvent;
use empc_regions::Polytope;
use html_common::{between, build, build_slice, oass_path, work_dir, Fixture};
use serde_json::Value;

/// The browser binary, if any.
fn chromium() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("EMPC_CHROMIUM") {
        return Some(PathBuf::from(path));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .flat_map(|dir| ["chromium", "chromium-browser"].map(|name| dir.join(name)))
        .find(|p| p.is_file())
}

/// Runs headless chromium on `url` with `extra` flags and returns stdout.
/// A browser that hangs is killed after two minutes (a guard, not a
/// timing assertion).
fn run_chromium(browser: &Path, profile: &Path, url: &str, extra: &[String]) -> String {
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let started = Instant::now();
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut text).unwrap();
        text
    });
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "chromium exited with {status}");
            break;
        }
        if started.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    reader.join().unwrap()
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&")
}

/// The self-test record of a dumped DOM.
fn selftest(dom: &str) -> Value {
    let raw = between(dom, r#"<pre id="selftest" hidden="">"#, "</pre>")
        .unwrap_or_else(|| panic!("no #selftest element in the DOM:\n{dom}"));
    serde_json::from_str(&unescape(raw)).unwrap_or_else(|e| panic!("{e}: {raw}"))
}

/// The trace's added and removed rows, in step order with each group of
/// simultaneous changes (taus within 1e-6) in the page's order: removals,
/// then additions, each by row.
fn expected_changes(trace: &empc::trace::Trace) -> Vec<(f64, usize, &'static str)> {
    let mut events: Vec<(f64, usize, &'static str)> = trace
        .steps
        .iter()
        .filter_map(|s| match s.event {
            TraceEvent::Added { row } => Some((s.tau_to, row, "added")),
            TraceEvent::Removed { row } => Some((s.tau_to, row, "removed")),
            _ => None,
        })
        .collect();
    let mut start = 0;
    for k in 1..=events.len() {
        if k == events.len() || (events[k].0 - events[k - 1].0).abs() > 1e-6 {
            events[start..k].sort_by_key(|&(_, row, kind)| (kind != "removed", row));
            start = k;
        }
    }
    events
}

/// Opens `fx.page#selftest` and checks the record: `shapes` region shapes,
/// the crossings visited in order carry the trace's changes, no request.
fn check_stepping(browser: &Path, dir: &Path, fx: &Fixture, shapes: usize) {
    let url = format!("file://{}#selftest", fx.page.display());
    let dom = run_chromium(browser, &dir.join("profile"), &url, &["--dump-dom".into()]);
    let record = selftest(&dom);
    assert_eq!(record["source"], "trace:0");
    check_record(&dom, &record, &fx.trace, shapes);
}

/// Checks a self-test record against the changes of `trace`.
fn check_record(dom: &str, record: &Value, trace: &empc::trace::Trace, shapes: usize) {
    // One shape per region, in the record and in the DOM itself.
    assert_eq!(record["regions_drawn"], shapes, "{record}");
    assert_eq!(dom.matches("data-region=\"").count(), shapes);

    let events = expected_changes(trace);
    assert!(events.len() >= 2, "{events:?}");
    let markers = record["crossing_markers"].as_u64().unwrap() as usize;
    assert_eq!(dom.matches("data-crossing=\"").count(), markers);

    // Stepping: markers 0, 1, ... in order, then the last one stays; each
    // visited crossing's rows, flattened, are the trace's event rows.
    let visited = record["visited"].as_array().unwrap();
    assert_eq!(visited.len(), markers + 1);
    let mut walked = Vec::new();
    for (k, v) in visited.iter().enumerate() {
        assert_eq!(v["marker"], k.min(markers - 1), "step {k}: {v}");
        if k < markers {
            let tau = v["tau"].as_f64().unwrap();
            for key in ["removed", "added"] {
                let mut rows: Vec<u64> = v[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|r| r.as_u64().unwrap())
                    .collect();
                rows.sort_unstable();
                walked.extend(rows.into_iter().map(|r| (tau, r as usize, key)));
            }
            assert!(
                v["text"].as_str().unwrap().contains("New active set"),
                "{v}"
            );
        }
    }
    assert_eq!(walked.len(), events.len(), "{walked:?} vs {events:?}");
    for ((tg, rg, kg), (te, re, ke)) in walked.iter().zip(&events) {
        assert_eq!((rg, kg), (re, ke), "{walked:?} vs {events:?}");
        assert!((tg - te).abs() < 1e-6, "tau {tg} vs {te}");
    }

    // No request: no CSP violation, no src/href attribute anywhere.
    assert_eq!(record["csp_violations"], serde_json::json!([]), "{record}");
    for attr in [" src=", " href="] {
        assert!(!dom.contains(attr), "the DOM has a{attr} attribute");
    }
}

#[test]
fn stepping_in_chromium_visits_the_oass_events() {
    let Some(browser) = chromium() else {
        eprintln!(
            "skipping html_browser: no chromium on PATH (apt-get install -y chromium, or set EMPC_CHROMIUM)"
        );
        return;
    };
    let dir = work_dir("html_browser");
    let fx = build(&dir, &["--ns", "3"]);
    check_stepping(&browser, &dir, &fx, fx.partition.regions.len());

    // A screenshot at laptop size, kept for people to look at.
    let shot = dir.join("oass.png");
    run_chromium(
        &browser,
        &dir.join("profile"),
        &format!("file://{}", fx.page.display()),
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1366,900".into(),
        ],
    );
    let png = std::fs::read(&shot).expect("the screenshot");
    assert!(png.starts_with(b"\x89PNG"), "not a PNG");
    eprintln!("screenshot: {}", shot.display());
}

#[test]
fn two_clicks_in_chromium_make_a_path_that_oass_agrees_with() {
    let Some(browser) = chromium() else {
        eprintln!("skipping html_browser: no chromium on PATH");
        return;
    };
    let dir = work_dir("html_browser_clicks");
    let fx = build(&dir, &[]);
    let url = format!("file://{}#selftest-clicks", fx.page.display());
    let dom = run_chromium(&browser, &dir.join("profile"), &url, &["--dump-dom".into()]);
    let record = selftest(&dom);
    assert_eq!(record["source"], "user", "{record}");
    let point = |key: &str| -> Vec<f64> {
        record[key]
            .as_array()
            .unwrap_or_else(|| panic!("{key}: {record}"))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    // The online solver on the path the clicks made.
    let trace = oass_path(&fx.partition, &point("path_from"), &point("path_to"));
    check_record(&dom, &record, &trace, fx.partition.regions.len());
}

#[test]
fn a_trace_opened_in_the_page_is_drawn_and_marked_unverified() {
    let Some(browser) = chromium() else {
        eprintln!("skipping html_browser: no chromium on PATH");
        return;
    };
    let dir = work_dir("html_browser_open");
    let fx = build(&dir, &[]);
    // The page feeds the embedded trace's JSON text through its file loader.
    let url = format!("file://{}#selftest-open", fx.page.display());
    let dom = run_chromium(&browser, &dir.join("profile"), &url, &["--dump-dom".into()]);
    let record = selftest(&dom);
    assert_eq!(record["source"], "trace:1", "{record}");
    assert!(
        record["verdict"].as_str().unwrap().contains("not verified"),
        "{record}"
    );
    check_record(&dom, &record, &fx.trace, fx.partition.regions.len());
}

#[test]
fn a_slice_in_chromium_draws_the_regions_meeting_the_plane() {
    let Some(browser) = chromium() else {
        eprintln!("skipping html_browser: no chromium on PATH");
        return;
    };
    let dir = work_dir("html_browser_slice");
    let fx = build_slice(&dir, &[]);
    // The regions whose section by theta3 = 1 has an interior: a Chebyshev
    // ball of the restricted rows, A_(0,1) u <= b - A_2 * 1.
    let meeting = fx
        .partition
        .regions
        .iter()
        .filter(|r| {
            let a = &r.polytope.a;
            let plane = a.columns(0, 2).into_owned();
            let rhs = &r.polytope.b - a.column(2) * 1.0;
            Polytope::new(plane, rhs, r.polytope.origins.clone())
                .chebyshev(&empc::Tolerances::default())
                .is_some_and(|(_, radius)| radius > 1e-6)
        })
        .count();
    assert!(meeting >= 3 && meeting <= fx.partition.regions.len());
    check_stepping(&browser, &dir, &fx, meeting);
}

#[test]
fn an_injected_request_is_caught() {
    let Some(browser) = chromium() else {
        eprintln!("skipping html_browser: no chromium on PATH");
        return;
    };
    let dir = work_dir("html_browser_request");
    let fx = build(&dir, &[]);
    let page = std::fs::read_to_string(&fx.page).unwrap();
    let bad = page.replacen(
        "<header>",
        "<header><img alt=\"\" src=\"http://127.0.0.1:9/pixel.png\">",
        1,
    );
    assert_ne!(bad, page);
    let bad_path = dir.join("with-request.html");
    std::fs::write(&bad_path, bad).unwrap();
    let url = format!("file://{}#selftest", bad_path.display());
    let dom = run_chromium(&browser, &dir.join("profile"), &url, &["--dump-dom".into()]);
    let record = selftest(&dom);
    let violations = record["csp_violations"].as_array().unwrap();
    assert!(
        violations
            .iter()
            .any(|v| v.as_str().unwrap().contains("127.0.0.1")),
        "{record}"
    );
}
