//! `empc locate` through the search tree, stored (`empc export tree`) or
//! built on the fly, on z = min(theta, 1) componentwise over [-3, 3]^2: the
//! law is known in closed form, and theta outside the box is "outside".

use empc_testkit::{empc, scratch_dir};
use serde_json::Value;

#[test]
fn locate_by_the_tree_stored_or_not_and_outside() {
    let dir = scratch_dir("locate_tree");
    let problem = empc_testkit::clip_problem();
    let problem_path = dir.join("clip.json");
    std::fs::write(&problem_path, problem.to_string()).unwrap();
    let plain = dir.join("plain.json");
    let stored = dir.join("stored.json");
    assert!(
        empc!(&[
            "regions",
            problem_path.to_str().unwrap(),
            "-o",
            plain.to_str().unwrap()
        ])
        .code
            == 0
    );
    let out = empc!(&[
        "export",
        "tree",
        plain.to_str().unwrap(),
        "-o",
        stored.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.code == 0, "{}", out.stderr);
    let summary: Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(summary["regions"], 4);
    assert!(summary["tree"]["depth"].as_u64().unwrap() >= 2, "{summary}");
    let text = std::fs::read_to_string(&stored).unwrap();
    assert!(text.contains("empc-search-tree-v2"));
    for file in [&plain, &stored] {
        for (theta, z) in [
            ("2,-1", [1.0, -1.0]),
            ("0.5,2.5", [0.5, 1.0]),
            ("-2,-2", [-2.0, -2.0]),
        ] {
            let out = empc!(&["locate", file.to_str().unwrap(), "--theta", theta, "--json"]);
            assert!(out.code == 0);
            let located: Value = serde_json::from_str(&out.stdout).unwrap();
            assert_eq!(located["inside"], true);
            let got: Vec<f64> = serde_json::from_value(located["z"].clone()).unwrap();
            assert!(
                got.iter().zip(z).all(|(a, b)| (a - b).abs() < 1e-9),
                "theta {theta}: {got:?}"
            );
        }
        let out = empc!(&[
            "locate",
            file.to_str().unwrap(),
            "--theta",
            "3.5,0",
            "--json",
        ]);
        assert_eq!(out.code, 1);
        let located: Value = serde_json::from_str(&out.stdout).unwrap();
        assert_eq!(located["inside"], false);
        assert_eq!(located["region"], Value::Null);
    }
}
