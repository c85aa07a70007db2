//! The closed loop on the toy network: records have one entry per cycle,
//! runs repeat under a seed, and the plant conserves vehicles.

use empc::traffic::closed_loop::{run, FixedTime};
use empc::traffic::scenario::{Scenario, ScenarioKind};
use empc::traffic::Network;

#[test]
fn fixed_time_runs_are_seeded_and_complete() {
    let net = Network::toy();
    let scenario = Scenario::new(ScenarioKind::Random, 12, 21);
    let a = run(&net, &scenario, &mut FixedTime::new(&net)).unwrap();
    let b = run(&net, &scenario, &mut FixedTime::new(&net)).unwrap();
    assert_eq!(a, b);
    for len in [
        a.changes.len(),
        a.changes_total.len(),
        a.cpu_ms.len(),
        a.u.len(),
        a.queues.len(),
    ] {
        assert_eq!(len, 12);
    }
    assert!(a
        .u
        .iter()
        .all(|u| u.iter().all(|&g| (g - 27.5).abs() < 1e-12)));
    assert!(a.arrived >= a.served && a.served > 0);
    assert!(a.tts_veh_h > 0.0 && a.mean_queue > 0.0 && a.max_queue <= 100.0);
}

/// The 2D example as a network file gives exactly the built-in traffic2d
/// MPC (soft variant): the same condensed mpQP.
#[test]
fn traffic2d_network_file_is_the_papers_2d_example() {
    use empc::examples::{traffic2d, Traffic2dVariant};
    use empc::mpc::condense;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/traffic2d-network.toml");
    let net = Network::read(path).unwrap();
    let ours = condense(&net.mpc_spec()).unwrap();
    let builtin = condense(&traffic2d(3, Traffic2dVariant::Base, true)).unwrap();
    assert!((ours.h() - builtin.h()).amax() < 1e-12);
    assert!((ours.f() - builtin.f()).amax() < 1e-12);
    assert!((ours.f_theta() - builtin.f_theta()).amax() < 1e-12);
    assert!((ours.g() - builtin.g()).amax() < 1e-12);
    assert!((ours.w() - builtin.w()).amax() < 1e-12);
    assert!((ours.s_theta() - builtin.s_theta()).amax() < 1e-12);
}
