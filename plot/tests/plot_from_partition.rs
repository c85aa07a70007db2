//! Scenes from computed partitions: the enumerated partition of the shared
//! traffic2d-N2 problem with real OASS homotopies over it (one per control
//! cycle, and the real-time variant's sample intervals), and slices of a
//! three-parameter box QP whose regions are known by hand.

mod plot_support;

use empc::oass::{Budget, OnlineSolver};
use empc::trace::Trace;
use empc::{Mpqp, MpqpData, MpqpFile, Tolerances};
use empc_plot::overlay::sample_interval_paths;
use empc_plot::{
    path_from_trace, render_png, render_svg, ColorBy, LabelMode, PartitionScene, PlotOptions,
    SceneOptions, Slice, TraceOverlayOptions,
};
use empc_regions::{explore_file, ExploreOptions, Partition};
use nalgebra::{DMatrix, DVector};
use plot_support::{out_dir, read_problem};

fn traffic_partition() -> Partition {
    let file = read_problem("traffic2d-N2.json");
    explore_file(&file, &ExploreOptions::default(), &mut |_| {}).unwrap()
}

/// OASS from x(t) to x(t+1) for each consecutive pair, as traces.
fn homotopies(qp: &Mpqp, states: &[[f64; 2]]) -> Vec<Trace> {
    let mut solver = OnlineSolver::new(qp, Tolerances::default());
    let theta = |s: [f64; 2]| DVector::from_vec(s.to_vec());
    solver.cold_start(&theta(states[0])).unwrap();
    states
        .windows(2)
        .map(|w| {
            let initial = solver.solution().clone();
            let h = solver.homotopy(&theta(w[1]), Budget::unlimited()).unwrap();
            h.to_trace(&theta(w[0]), &theta(w[1]), &initial, "traffic2d-N2")
        })
        .collect()
}

#[test]
fn partition_scene_draws_every_region_and_its_paths() {
    let partition = traffic_partition();
    let k = partition.regions.len();
    let options = SceneOptions {
        label: LabelMode::ActiveSet,
        ..Default::default()
    };
    let mut scene = PartitionScene::from_partition(&partition, &options).unwrap();
    assert_eq!(scene.cells.len(), k);
    assert!(scene.outline.len() >= 3 && !scene.infeasible.is_empty());
    // Every facet neighbour pair is an adjacency of the scene.
    for r in &partition.regions {
        for n in r.neighbors.iter().flatten() {
            assert!(
                scene.adjacency.contains(&(r.id.min(*n), r.id.max(*n))),
                "{} - {n}",
                r.id
            );
        }
    }
    let qp = &partition.problem.problem;
    // Three control cycles across the partition (the paper's Figure 3).
    let cycles = homotopies(
        qp,
        &[[110.0, 8.0], [70.0, 40.0], [30.0, 70.0], [10.0, 15.0]],
    );
    let mut breakpoints = 0;
    for (t, trace) in cycles.iter().enumerate() {
        trace.validate(qp.n(), qp.p()).unwrap();
        let path = path_from_trace(
            trace,
            &TraceOverlayOptions {
                name: "MPC-oass: one homotopy per cycle".into(),
                start_label: Some(format!("x({})", t + 1)),
                end_label: (t + 1 == cycles.len()).then(|| format!("x({})", t + 2)),
                ..Default::default()
            },
        )
        .unwrap();
        breakpoints += path.breakpoints.len();
        scene.paths.push(path);
    }
    assert!(breakpoints >= 2, "the cycles cross region boundaries");
    // The real-time variant: cycle 2 split into four sample intervals whose
    // measured states bend away from the straight line (Fig. 4).
    let samples = [
        [70.0, 40.0],
        [62.0, 52.0],
        [50.0, 60.0],
        [40.0, 66.0],
        [30.0, 70.0],
    ];
    let intervals = homotopies(qp, &samples);
    let sub = sample_interval_paths(
        &intervals,
        2,
        (0, 1),
        "MPC-ours: sample intervals of cycle 2",
        5,
    )
    .unwrap();
    breakpoints += sub.iter().map(|p| p.breakpoints.len()).sum::<usize>();
    scene.paths.extend(sub);

    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    assert_eq!(svg.matches(r#"class="region""#).count(), k);
    assert_eq!(svg.matches(r#"class="breakpoint""#).count(), breakpoints);
    let dir = out_dir();
    std::fs::write(dir.join("partition-traffic2d-N2.svg"), &svg).unwrap();
    render_png(
        &scene,
        &PlotOptions::default(),
        dir.join("partition-traffic2d-N2.png"),
        1200,
        900,
    )
    .unwrap();
}

#[test]
fn scalar_colouring_has_a_value_per_region() {
    let partition = traffic_partition();
    for color in [ColorBy::Cost, ColorBy::Input(0), ColorBy::ActiveCount] {
        let options = SceneOptions {
            color,
            ..Default::default()
        };
        let scene = PartitionScene::from_partition(&partition, &options).unwrap();
        assert!(
            scene
                .cells
                .iter()
                .all(|c| c.value.is_some_and(f64::is_finite)),
            "{color:?}"
        );
        // Cost and input are fields over each region, one number otherwise;
        // a field at its centre is the region's value.
        for c in &scene.cells {
            assert_eq!(
                c.shading.is_some(),
                color != ColorBy::ActiveCount,
                "{color:?}"
            );
            if let Some(s) = &c.shading {
                assert_eq!(c.value, Some(s.value(s.center)));
            }
        }
        // The optimal cost and z are continuous in theta: neighbours' fields
        // agree at the vertices they share.
        if color != ColorBy::ActiveCount {
            let scale = scene
                .cells
                .iter()
                .filter_map(|c| c.value)
                .fold(1.0_f64, |m, v| m.max(v.abs()));
            let by_id = |id: usize| scene.cells.iter().find(|c| c.id == id).unwrap();
            let mut shared = 0;
            for &(a, b) in &scene.adjacency {
                let (ca, cb) = (by_id(a), by_id(b));
                for &v in &ca.vertices {
                    if empc_plot::geometry::boundary_distance(&cb.vertices, v).abs() < 1e-6 {
                        shared += 1;
                        let (fa, fb) = (ca.shading.unwrap().value(v), cb.shading.unwrap().value(v));
                        assert!(
                            (fa - fb).abs() <= 1e-6 * scale,
                            "{color:?} jumps between {a} and {b} at {v:?}: {fa} vs {fb}"
                        );
                    }
                }
            }
            assert!(
                shared >= scene.adjacency.len(),
                "{shared} shared vertices checked"
            );
        }
        let plot = PlotOptions {
            color: options.color_mode(&partition.problem),
            ..Default::default()
        };
        let svg = render_svg(&scene, &plot).unwrap();
        assert_eq!(
            svg.matches(r#"class="region""#).count(),
            partition.regions.len()
        );
        let polygons = svg.matches("<polygon").count();
        if color == ColorBy::ActiveCount {
            assert_eq!(polygons, partition.regions.len() + scene.infeasible.len());
        } else {
            assert!(
                polygons > 10 * partition.regions.len(),
                "shaded: {polygons} polygons"
            );
        }
        if color == ColorBy::Cost {
            render_png(
                &scene,
                &plot,
                out_dir().join("partition-traffic2d-N2-cost.png"),
                1200,
                900,
            )
            .unwrap();
        }
    }
}

/// min 1/2 |z|^2 + theta'z subject to -1 <= z_i <= 1, theta in [-2, 2]^3:
/// z_i = clamp(-theta_i), 27 regions (each coordinate free, at its upper or
/// at its lower bound).
fn box_qp() -> MpqpFile {
    let mut g = DMatrix::zeros(6, 3);
    for i in 0..3 {
        g[(i, i)] = 1.0;
        g[(i + 3, i)] = -1.0;
    }
    let data = MpqpData {
        h: DMatrix::identity(3, 3),
        f: DVector::zeros(3),
        f_theta: DMatrix::identity(3, 3),
        g,
        w: DVector::from_element(6, 1.0),
        s_theta: DMatrix::zeros(6, 3),
        equalities: vec![],
        theta_a: DMatrix::from_fn(6, 3, |r, c| {
            if r % 3 == c {
                if r < 3 {
                    1.0
                } else {
                    -1.0
                }
            } else {
                0.0
            }
        }),
        theta_b: DVector::from_element(6, 2.0),
    };
    let tol = Tolerances::default();
    MpqpFile::new(
        "box3",
        "three clamped coordinates",
        Mpqp::new(data, &tol).unwrap(),
    )
}

#[test]
fn slices_of_a_three_parameter_partition() {
    let partition = explore_file(&box_qp(), &ExploreOptions::default(), &mut |_| {}).unwrap();
    assert_eq!(partition.regions.len(), 27);
    for at3 in [0.0, 1.5] {
        let options = SceneOptions {
            slice: Some(Slice {
                axes: (0, 1),
                at: DVector::from_vec(vec![0.0, 0.0, at3]),
            }),
            ..Default::default()
        };
        let scene = PartitionScene::from_partition(&partition, &options).unwrap();
        // The plane theta_3 = c meets the 9 regions with z_3 in one state.
        assert_eq!(scene.cells.len(), 9, "theta_3 = {at3}");
        assert!(scene.infeasible.is_empty(), "every QP is feasible");
        let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
        assert_eq!(svg.matches(r#"class="region""#).count(), 9);
    }
    // p = 3 without a slice, and bad slices, are errors naming the field.
    let no_slice =
        PartitionScene::from_partition(&partition, &SceneOptions::default()).unwrap_err();
    assert!(no_slice.to_string().contains("slice"), "{no_slice}");
    let same_axes = SceneOptions {
        slice: Some(Slice {
            axes: (1, 1),
            at: DVector::zeros(3),
        }),
        ..Default::default()
    };
    assert!(PartitionScene::from_partition(&partition, &same_axes).is_err());
    let short_point = SceneOptions {
        slice: Some(Slice {
            axes: (0, 1),
            at: DVector::zeros(2),
        }),
        ..Default::default()
    };
    assert!(PartitionScene::from_partition(&partition, &short_point).is_err());
}
