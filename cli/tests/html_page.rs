//! `empc html` end to end: the page built from a real partition and OASS
//! trace holds one `data-region` shape per region once its script has run
//! (checked in `html_browser.rs`), embeds the partition and the trace as a
//! JSON block that parses back to what was written, carries the verifier's
//! verdict, and refers to nothing outside itself. Bad input exits with 2.

mod html_common;

use empc::trace::TraceEvent;
use html_common::{between, build, build_slice, empc, work_dir};
use serde_json::Value;

fn embedded(page: &str) -> Value {
    let json = between(
        page,
        r#"<script type="application/json" id="empc-data">"#,
        "</script>",
    )
    .expect("the data block");
    assert!(!json.contains('<'), "a raw < in the data block");
    serde_json::from_str(json).expect("the data block is JSON")
}

#[test]
fn page_embeds_partition_trace_and_verdict() {
    let dir = work_dir("html_page_embeds");
    let fx = build(&dir, &["--ns", "3"]);
    let page = std::fs::read_to_string(&fx.page).unwrap();
    let data = embedded(&page);
    assert_eq!(data["format"], "empc-html-data-v1");
    assert_eq!(data["ns"], 3);

    // The partition as exported, region by region.
    let regions = data["partition"]["regions"].as_array().unwrap();
    assert_eq!(regions.len(), fx.partition.regions.len());
    let original: Value =
        serde_json::from_str(&std::fs::read_to_string(&fx.partition_path).unwrap()).unwrap();
    assert_eq!(data["partition"]["regions"], original["regions"]);
    let labels = data["partition"]["problem"]["meta"]["row_labels"]
        .as_array()
        .expect("the example's row labels travel with the partition");
    assert_eq!(labels.len(), fx.partition.problem.problem.m());

    // Neighbours get different colours.
    let colors = data["colors"].as_array().unwrap();
    assert_eq!(colors.len(), regions.len());
    for r in &fx.partition.regions {
        for &other in r.neighbors.iter().flatten() {
            assert_ne!(colors[r.id], colors[other], "regions {} and {other}", r.id);
        }
    }

    // The trace, its event rows, the verdict and the split counts.
    let traces = data["traces"].as_array().unwrap();
    assert_eq!(traces.len(), 1);
    let t = &traces[0];
    assert_eq!(t["name"], "trace.json");
    let back: empc::trace::Trace = serde_json::from_value(t["trace"].clone()).unwrap();
    assert_eq!(back, fx.trace);
    let changes: Vec<(usize, &str)> = fx
        .trace
        .steps
        .iter()
        .filter_map(|s| match s.event {
            TraceEvent::Added { row } => Some((row, "added")),
            TraceEvent::Removed { row } => Some((row, "removed")),
            _ => None,
        })
        .collect();
    assert!(changes.len() >= 2, "a path with few changes: {changes:?}");
    let events: Vec<(usize, &str)> = t["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["row"].as_u64().unwrap() as usize,
                e["kind"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(events, changes);
    assert_eq!(t["verdict"]["ok"], true, "{}", t["verdict"]);
    let checks = &t["verdict"]["report"]["checks"];
    for name in ["homotopy.kkt", "homotopy.event", "homotopy.transition"] {
        assert!(
            checks[name]["checked"].as_u64().unwrap() > 0,
            "{name}: {checks}"
        );
    }
    assert!(fx.stdout.contains("trace.json: verified"), "{}", fx.stdout);
    let split = t["split"]["changes"].as_array().unwrap();
    assert_eq!(split.len(), 3);
    let split_total: u64 = split.iter().map(|c| c.as_u64().unwrap()).sum();
    assert!(split_total as usize >= changes.len());

    // Self-contained: a CSP that forbids fetches, no external references.
    assert!(page.contains("default-src 'none'"));
    for attr in ["src=", "href="] {
        assert!(!page.contains(attr), "the page has a {attr} attribute");
    }
    assert!(!page.contains("url(http"), "a remote url() in the CSS");
    assert!(
        page.contains("data-region"),
        "the script that draws the regions"
    );
}

#[test]
fn a_wrong_trace_is_drawn_with_a_failed_verdict() {
    let dir = work_dir("html_page_wrong_trace");
    let fx = build(&dir, &[]);
    // Name another row in the first added event: the event and transition
    // checks must object, and the page still shows the trace.
    let mut bad = fx.trace.clone();
    let k = bad
        .steps
        .iter()
        .position(|s| matches!(s.event, TraceEvent::Added { .. }))
        .unwrap();
    let TraceEvent::Added { row } = bad.steps[k].event else {
        unreachable!()
    };
    let other = (0..fx.partition.problem.problem.m())
        .find(|&r| r != row && !bad.steps[k].active_set.contains(r))
        .unwrap();
    bad.steps[k].event = TraceEvent::Added { row: other };
    let bad_path = dir.join("bad-trace.json");
    bad.write(&bad_path).unwrap();
    let page_path = dir.join("bad.html");
    let out = empc()
        .arg("html")
        .arg(&fx.partition_path)
        .arg("--trace")
        .arg(&bad_path)
        .arg("-o")
        .arg(&page_path)
        .output()
        .unwrap();
    // The page is written, and the exit says that a trace it shows fails.
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("bad-trace.json: FAILED"), "{stdout}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("1 trace failed verification: bad-trace.json"),
        "{stderr}"
    );
    let data = embedded(&std::fs::read_to_string(&page_path).unwrap());
    let verdict = &data["traces"][0]["verdict"];
    assert_eq!(verdict["ok"], false);
    assert!(
        verdict["report"]["checks"]["homotopy.event"]["failed"]
            .as_u64()
            .unwrap()
            > 0
    );
    assert_eq!(data["traces"][0]["events"][0]["row"], other);
}

#[test]
fn bad_inputs_exit_with_2() {
    let dir = work_dir("html_page_bad");
    let fx = build(&dir, &[]);
    let run = |args: &[&str]| {
        let out = empc().arg("html").args(args).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let page = dir.join("x.html");
    let page = page.to_str().unwrap();
    let partition = fx.partition_path.to_str().unwrap();

    let (code, err) = run(&[partition, "--ns", "0", "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--ns"), "{err}");

    // A trace of the wrong dimension.
    let mut wrong = fx.trace.clone();
    wrong.theta_from = nalgebra::DVector::from_vec(vec![1.0, 2.0, 3.0]);
    let wrong_path = dir.join("wrong-trace.json");
    wrong.write(&wrong_path).unwrap();
    let (code, err) = run(&[
        partition,
        "--trace",
        wrong_path.to_str().unwrap(),
        "-o",
        page,
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("theta_from"), "{err}");

    // Not a partition.
    let (code, err) = run(&[fx.trace_path.to_str().unwrap(), "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("format"), "{err}");

    // The valid twin succeeds.
    let (code, err) = run(&[
        partition,
        "--trace",
        fx.trace_path.to_str().unwrap(),
        "-o",
        page,
    ]);
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn teaching_page_doc_example_runs() {
    let readme = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/teaching-page.md");
    let text = std::fs::read_to_string(&readme).unwrap();
    let section = text
        .split_once("# The teaching page")
        .expect("the teaching-page doc")
        .1;
    let block = between(section, "```sh\n", "```").expect("the example block");
    let dir = work_dir("html_readme_example");
    let mut commands = 0;
    for line in block.lines().filter(|l| !l.trim().is_empty()) {
        let mut words = line.split_whitespace();
        assert_eq!(words.next(), Some("empc"), "{line}");
        let out = empc().args(words).current_dir(&dir).output().unwrap();
        assert!(
            out.status.success(),
            "{line}:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        commands += 1;
    }
    assert_eq!(commands, 4);
    let data = embedded(&std::fs::read_to_string(dir.join("oass.html")).unwrap());
    assert_eq!(data["traces"][0]["verdict"]["ok"], true);
    assert!(!data["traces"][0]["events"].as_array().unwrap().is_empty());
}

#[test]
fn a_slice_for_p_3_is_embedded_and_checked() {
    let dir = work_dir("html_page_slice");
    let fx = build_slice(&dir, &[]);
    let data = embedded(&std::fs::read_to_string(&fx.page).unwrap());
    assert_eq!(data["view"]["axes"], serde_json::json!([0, 1]));
    assert_eq!(data["view"]["at"], serde_json::json!([0.0, 0.0, 1.0]));
    assert_eq!(
        data["traces"][0]["verdict"]["ok"], true,
        "{}",
        data["traces"][0]["verdict"]
    );

    let run = |args: &[&str]| {
        let out = empc().arg("html").args(args).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let partition = fx.partition_path.to_str().unwrap();
    let trace = fx.trace_path.to_str().unwrap();
    let page = dir.join("x.html");
    let page = page.to_str().unwrap();
    // p = 3 needs a plane.
    let (code, err) = run(&[partition, "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--slice i,j --at theta"), "{err}");
    // Axes must be two different coordinates below p.
    let (code, err) = run(&[partition, "--slice", "0,3", "--at", "0,0,1", "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = run(&[partition, "--slice", "1,1", "--at", "0,0,1", "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = run(&[partition, "--slice", "0,1", "--at", "0,1", "-o", page]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--at"), "{err}");
    // The trace lies in theta3 = 1, not in theta3 = 0.5.
    let (code, err) = run(&[
        partition, "--slice", "0,1", "--at", "0,0,0.5", "--trace", trace, "-o", page,
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("leaves the plane"), "{err}");
    // Its valid twin.
    let (code, err) = run(&[
        partition, "--slice", "0,1", "--at", "9,9,1", "--trace", trace, "-o", page,
    ]);
    assert_eq!(code, Some(0), "{err}");
}
