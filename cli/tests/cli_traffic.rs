//! `empc traffic --json`: the documented keys, one entry per cycle, the same
//! control for every strategy, and bad arguments exit 2.

use std::process::Command;

fn empc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_empc"))
}

#[test]
fn traffic_json_has_the_documented_keys() {
    let run = empc()
        .args([
            "traffic",
            "--scenario",
            "random",
            "--cycles",
            "6",
            "--ns",
            "4",
            "--seed",
            "3",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(v["scenario"], "random");
    assert_eq!(v["cycles"], 6);
    let mpc_u = v["strategies"]["mpc"]["u"].as_array().unwrap().clone();
    for key in ["mpc", "oass", "ours", "ours_predicted"] {
        let s = &v["strategies"][key];
        for array in ["changes", "changes_total", "cpu_ms", "cpu_ms_total", "u"] {
            assert_eq!(s[array].as_array().map(Vec::len), Some(6), "{key}.{array}");
        }
        assert!(s["tts_veh_h"].as_f64().unwrap() > 0.0);
        assert!(s["mean_queue"].as_f64().is_some());
        for (a, b) in s["u"].as_array().unwrap().iter().zip(&mpc_u) {
            for (x, y) in a.as_array().unwrap().iter().zip(b.as_array().unwrap()) {
                assert!(
                    (x.as_f64().unwrap() - y.as_f64().unwrap()).abs() < 1e-6,
                    "{key}"
                );
            }
        }
    }
}

#[test]
fn traffic_bad_arguments_exit_2() {
    for args in [
        vec!["traffic", "--scenario", "rush"],
        vec!["traffic", "--strategy", "magic"],
        vec!["traffic", "--ns", "0"],
        vec!["traffic", "--network", "/nonexistent/net.toml"],
    ] {
        let run = empc().args(&args).output().unwrap();
        assert_eq!(
            run.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
}

#[test]
fn traffic_baselines_table_names_every_solver() {
    let run = empc()
        .args([
            "traffic",
            "--strategy",
            "oass",
            "--cycles",
            "3",
            "--baselines",
            "5",
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let md = String::from_utf8_lossy(&run.stdout);
    for solver in [
        "mpc (cold homotopy)",
        "primal active set",
        "| oass |",
        "clarabel (cold)",
    ] {
        assert!(md.contains(solver), "missing {solver}:\n{md}");
    }
    let few = empc()
        .args(["traffic", "--cycles", "3", "--baselines", "2"])
        .output()
        .unwrap();
    assert_eq!(few.status.code(), Some(2));
}

/// The formulation study at N = 2: every formulation enumerated, and the
/// base reading (P = Q, R as printed, cycle row <=, x(1..N), e = 38, hard)
/// has the region count of the shared file's independent truth.
#[test]
fn formulation_study_at_horizon_2() {
    let run = empc()
        .args(["study", "formulations", "--horizons", "2", "--json"])
        .output()
        .unwrap();
    // Exit 0 only when every formulation enumerated completely; an
    // incomplete one is marked in its row and makes the run exit 1.
    let code = run.status.code();
    assert!(
        code == Some(0) || code == Some(1),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4 * 3 * 2 * 2 * 2 * 2);
    let incomplete = rows
        .iter()
        .filter(|r| {
            !matches!(
                r["outcome"]["kind"].as_str(),
                Some("complete" | "empty_feasible_set")
            )
        })
        .count();
    assert_eq!(
        code == Some(0),
        incomplete == 0,
        "exit {code:?}, {incomplete} incomplete"
    );
    let base = rows
        .iter()
        .find(|r| {
            r["terminal"] == "q"
                && r["r_scale"] == 1.0
                && r["cycle_equality"] == false
                && r["state_steps"] == "one_to_n"
                && r["e"] == 38.0
                && r["soft"] == false
        })
        .unwrap();
    let shared: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/problems/traffic2d-N2.json"
        ))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(base["regions"], shared["truth"]["regions"]);
    assert_eq!(base["outcome"]["kind"], "complete");
    assert_eq!(v["target"], 44);
    for r in rows {
        let matches = r["outcome"]["kind"] == "complete" && r["regions"] == 44;
        assert_eq!(r["equals_target"].as_bool(), Some(matches), "{r}");
    }
    let bad = empc()
        .args(["study", "formulations", "--horizons", "7"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}
