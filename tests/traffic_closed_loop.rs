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
