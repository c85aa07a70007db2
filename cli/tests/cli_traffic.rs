//! `empc traffic --json`: the documented keys, one entry per cycle, the same
//! control for every strategy, and bad arguments exit 2.

use empc_testkit::{empc, shared_path};

#[test]
fn traffic_json_has_the_documented_keys() {
    let run = empc!(&[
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
    .ok();
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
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
        let run = empc!(&args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
    }
    for (flag, value) in [
        ("--controller", "smart"),
        ("--cycle-row", "sometimes"),
        ("--input-reference", "nominal"),
        ("--arrivals", "bursty"),
        ("--travel", "teleport"),
        ("--queue-target", "1e9"),
        ("--soft-linear", "0"),
    ] {
        let run = empc!(&["traffic", "--cycles", "2", flag, value]);
        assert_eq!(run.code, 2, "{flag} {value}: {}", run.stderr);
        assert!(run.stderr.contains(flag), "{flag}: {}", run.stderr);
    }
}

#[test]
fn traffic_plant_layout_and_controller_options() {
    let run = empc!(&[
        "traffic",
        "--network",
        "grid2x2",
        "--controller",
        "tuc",
        "--arrivals",
        "deterministic",
        "--travel",
        "free-flow",
        "--cycles",
        "5",
        "--ns",
        "3",
        "--tts-seeds",
        "2",
    ])
    .ok();
    for needle in [
        "network `grid2x2`",
        "Controller: tuc (cycle row =, R on u - u_fixed, queue target 0 veh, soft weight 10)",
        "Plant: deterministic arrivals, free-flow travel.",
        "TTS over seeds 1..2",
        "| fixed-time | ",
        "| MPC, paper | ",
        "| MPC, tuc | ",
    ] {
        assert!(
            run.stdout.contains(needle),
            "missing `{needle}`:\n{}",
            run.stdout
        );
    }
    // A formulation that is neither variant gets its own row.
    let run = empc!(&[
        "traffic",
        "--strategy",
        "oass",
        "--cycles",
        "4",
        "--cycle-row",
        "equality",
        "--input-reference",
        "zero",
        "--queue-target",
        "-10",
        "--tts-seeds",
        "2",
    ])
    .ok();
    assert!(run.stdout.contains("Controller: custom"), "{}", run.stdout);
    assert!(
        run.stdout
            .contains("| MPC, cycle row =, R on u, queue target -10 veh, soft weight 10 | "),
        "{}",
        run.stdout
    );
}

#[test]
fn traffic_baselines_table_names_every_solver() {
    let run = empc!(&[
        "traffic",
        "--strategy",
        "oass",
        "--cycles",
        "3",
        "--baselines",
        "5",
    ])
    .ok();
    let md = &run.stdout;
    for solver in [
        "mpc (cold homotopy)",
        "primal active set",
        "| oass |",
        "clarabel (cold)",
    ] {
        assert!(md.contains(solver), "missing {solver}:\n{md}");
    }
    let few = empc!(&["traffic", "--cycles", "3", "--baselines", "2"]);
    assert_eq!(few.code, 2);
}

/// The formulation study at N = 2: every formulation enumerated, and the
/// base reading (P = Q, R as printed, cycle row <=, x(1..N), e = 38, hard)
/// has the region count of the shared file's independent truth.
#[test]
fn formulation_study_at_horizon_2() {
    let run = empc!(&["study", "formulations", "--horizons", "2", "--json"]);
    // Exit 0 only when every formulation enumerated completely; an
    // incomplete one is marked in its row and makes the run exit 1.
    let code = run.code;
    assert!(code == 0 || code == 1, "{}", run.stderr);
    let v: serde_json::Value = serde_json::from_str(&run.stdout).unwrap();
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
        code == 0,
        incomplete == 0,
        "exit {code}, {incomplete} incomplete"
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
        &std::fs::read_to_string(shared_path("problems", "traffic2d-N2.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(base["regions"], shared["truth"]["regions"]);
    assert_eq!(base["outcome"]["kind"], "complete");
    assert_eq!(v["target"], 44);
    for r in rows {
        let matches = r["outcome"]["kind"] == "complete" && r["regions"] == 44;
        assert_eq!(r["equals_target"].as_bool(), Some(matches), "{r}");
    }
    let bad = empc!(&["study", "formulations", "--horizons", "7"]);
    assert_eq!(bad.code, 2);
}

/// A formulation on which the warm homotopy's updated factors drifted: the
/// multipliers at the end of cycle 92's homotopy missed stationarity by
/// 2.4e-5 while the active rows held, so the closed loop's KKT check stopped
/// the run (exit 1). The end of a homotopy now checks stationarity too and
/// refactorizes.
#[test]
fn warm_homotopy_keeps_stationarity_where_its_factors_drift() {
    let run = empc!(&[
        "traffic",
        "--strategy",
        "oass",
        "--queue-target",
        "-100",
        "--soft-linear",
        "0.1",
        "--json",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}
