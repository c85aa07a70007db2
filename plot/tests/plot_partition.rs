//! Partition pictures, checked for structure (not pixels): one filled
//! polygon per region, one marker per breakpoint, PNGs of the requested
//! size, labels that are drawn or listed as too small. The brute-force
//! partitions of the shared traffic and PPOPT problems also leave SVG and
//! PNG files under the target directory for a person to look at.

mod plot_support;

use empc_plot::labels::break_lines;
use empc_plot::overlay::sample_interval_paths;
use empc_plot::{
    path_from_trace, render_png, render_svg, Breakpoint, BreakpointKind, ColorMode, PartitionScene,
    PathOverlay, PathStyle, PlotOptions, SceneBuilder, TraceOverlayOptions,
};
use plot_support::{out_dir, read_problem, BruteForce};

/// A k x k grid of unit squares with one path crossing it diagonally.
fn grid_scene(k: usize) -> PartitionScene {
    let mut b = SceneBuilder::new([0.0, 0.0, k as f64, k as f64 + 1.0])
        .title("grid")
        .axes("a", "b")
        .outline(vec![
            [0.0, 0.0],
            [k as f64, 0.0],
            [k as f64, k as f64 + 1.0],
            [0.0, k as f64 + 1.0],
        ])
        .infeasible_outside_cells();
    for i in 0..k {
        for j in 0..k {
            let (x, y) = (i as f64, j as f64);
            b = b.cell(
                i * k + j,
                vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]],
                format!("{}", i * k + j),
                Some((i + j) as f64),
            );
        }
    }
    let breakpoints = (1..k)
        .map(|i| Breakpoint {
            at: [i as f64, i as f64],
            text: format!("+{i}"),
            kind: BreakpointKind::Change,
            rows: vec![i],
        })
        .collect();
    b.path(PathOverlay {
        name: "diagonal".into(),
        points: vec![[0.2, 0.2], [k as f64 - 0.2, k as f64 - 0.2]],
        breakpoints,
        style: PathStyle::Homotopy,
        start_label: Some("x(t)".into()),
        end_label: Some("x(t+1)".into()),
    })
    .build()
}

/// Whether the SVG has a text element with exactly this content.
fn has_text(svg: &str, text: &str) -> bool {
    svg.contains(&format!(">\n{text}\n</text>"))
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

#[test]
fn k_cells_draw_k_polygons_and_one_marker_per_breakpoint() {
    let scene = grid_scene(5);
    assert_eq!(scene.adjacency.len(), 2 * 5 * 4, "grid neighbours");
    assert_eq!(scene.infeasible.len(), 1, "the strip above the grid");
    for color in [
        ColorMode::Region,
        ColorMode::Value {
            name: "i + j".into(),
        },
    ] {
        let svg = render_svg(
            &scene,
            &PlotOptions {
                color,
                ..Default::default()
            },
        )
        .unwrap();
        std::fs::write(out_dir().join("grid.svg"), &svg).unwrap();
        assert_eq!(svg.matches(r#"class="region""#).count(), 25);
        for id in [0, 12, 24] {
            assert_eq!(svg.matches(&format!(r#"data-region="{id}""#)).count(), 1);
        }
        assert_eq!(svg.matches(r#"class="infeasible""#).count(), 1);
        assert_eq!(svg.matches(r#"class="breakpoint""#).count(), 4);
        assert!(has_text(&svg, "x(t+1)") && has_text(&svg, "+3"));
    }
}

#[test]
fn a_chain_of_paths_names_each_joint_once() {
    let mut scene = grid_scene(3);
    let first = scene.paths[0].clone();
    let mut second = first.clone();
    second.points = vec![*first.points.last().unwrap(), [0.5, 2.5]];
    second.breakpoints.clear();
    second.start_label = Some("x(t+1)".into());
    second.end_label = Some("x(t+2)".into());
    scene.paths.push(second);
    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    assert_eq!(svg.matches(">\nx(t+1)\n</text>").count(), 1);
    assert!(has_text(&svg, "x(t+2)"));
}

#[test]
fn neighbouring_regions_get_different_fills() {
    let scene = grid_scene(4);
    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    // The fill of each region from its tagged polygon.
    let fill_of = |id: usize| {
        let tag = format!(r#"data-region="{id}""#);
        let at = svg.find(&tag).unwrap();
        let rest = &svg[at..];
        let f = rest.find("fill=\"").unwrap() + 6;
        rest[f..f + 7].to_string()
    };
    for &(a, b) in &scene.adjacency {
        assert_ne!(fill_of(a), fill_of(b), "regions {a} and {b}");
    }
}

#[test]
fn png_decodes_to_the_requested_size() {
    let scene = grid_scene(3);
    let dir = out_dir();
    for (w, h) in [(1200, 900), (640, 480)] {
        let path = dir.join(format!("grid-{w}x{h}.png"));
        render_png(&scene, &PlotOptions::default(), &path, w, h).unwrap();
        assert_eq!(png_size(&path), (w, h));
    }
    assert!(render_png(
        &scene,
        &PlotOptions::default(),
        dir.join("tiny.png"),
        20,
        20
    )
    .is_err());
}

#[test]
fn traffic2d_n2_with_homotopy_and_real_time_paths() {
    let file = read_problem("traffic2d-N2.json");
    let mut bf = BruteForce::new(&file.problem);
    bf.sample(140, 110);
    let mut scene = bf.scene("traffic2d-N2: critical regions and OASS paths");
    // The file's `truth` says 8 regions; a grid finds the larger ones (how
    // many of the slivers it catches depends on the last bits of the KKT
    // residuals, which differ between builds). Every region it finds must be
    // one the enumerator finds.
    let k = scene.cells.len();
    let partition = empc_regions::explore(&file.problem, &Default::default()).unwrap();
    assert!(k >= 5 && k <= partition.regions.len(), "{k} regions found");
    for (i, r) in bf.regions.iter().enumerate() {
        assert!(
            partition
                .regions
                .iter()
                .any(|p| p.active_set == r.active_set),
            "brute-force region {i} with active set {} is not in the partition",
            r.active_set
        );
    }
    let plain = bf_relabel(scene.clone(), &bf);
    render_png(
        &plain,
        &PlotOptions::default(),
        out_dir().join("traffic2d-N2-regions.png"),
        1200,
        900,
    )
    .unwrap();
    let trace = bf.trace([113.0, 5.0], [30.0, 78.0], 400);
    trace.validate(file.problem.n(), 2).unwrap();
    let path = path_from_trace(
        &trace,
        &TraceOverlayOptions {
            name: "MPC-oass: one homotopy per cycle".into(),
            start_label: Some("x(t)".into()),
            end_label: Some("x(t+1)".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let changes = trace
        .steps
        .iter()
        .filter(|s| !matches!(s.event, empc::trace::TraceEvent::Reached))
        .count();
    assert!(
        changes >= 3,
        "the path crosses several regions: {changes} changes"
    );
    let breakpoints = path.breakpoints.len();
    scene.paths.push(path);
    // The real-time variant: four sample intervals along a bent path.
    let samples = [
        [95.0, 55.0],
        [80.0, 45.0],
        [60.0, 40.0],
        [40.0, 25.0],
        [15.0, 10.0],
    ];
    let traces: Vec<_> = samples
        .windows(2)
        .map(|w| bf.trace(w[0], w[1], 200))
        .collect();
    let sub = sample_interval_paths(
        &traces,
        7,
        (0, 1),
        "MPC-ours: sample intervals of cycle 7",
        5,
    )
    .unwrap();
    let sub_breakpoints: usize = sub.iter().map(|p| p.breakpoints.len()).sum();
    scene.paths.extend(sub);
    let scene = bf_relabel(scene, &bf);

    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    assert_eq!(svg.matches(r#"class="region""#).count(), k);
    assert_eq!(
        svg.matches(r#"class="breakpoint""#).count(),
        breakpoints + sub_breakpoints
    );
    let dir = out_dir();
    std::fs::write(dir.join("traffic2d-N2.svg"), &svg).unwrap();
    render_png(
        &scene,
        &PlotOptions::default(),
        dir.join("traffic2d-N2.png"),
        1200,
        900,
    )
    .unwrap();
    let by_count = PlotOptions {
        color: ColorMode::Value {
            name: "active constraints".into(),
        },
        ..Default::default()
    };
    render_png(
        &scene,
        &by_count,
        dir.join("traffic2d-N2-active-count.png"),
        1200,
        900,
    )
    .unwrap();
    assert_eq!(png_size(&dir.join("traffic2d-N2.png")), (1200, 900));
}

/// Labels regions by active set, as `--label active-set` does.
fn bf_relabel(mut scene: PartitionScene, bf: &BruteForce) -> PartitionScene {
    for c in &mut scene.cells {
        c.label = bf.regions[c.id].active_set.to_string();
    }
    scene
}

/// 44 Voronoi cells of seeded sites, clustered so that some cells are
/// tiny: the size of the paper's Fig. 4 partition, with active-set-like
/// labels to crowd it.
fn voronoi_scene(n: usize) -> PartitionScene {
    use empc_plot::geometry::halfplane_polygon;
    use empc_testkit::Rng;
    let mut rng = empc_testkit::rng(0x9e37_79b9);
    let mut next = || rng.random::<f64>();
    let bounds = [0.0, 0.0, 140.0, 110.0];
    let sites: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            if k % 3 == 0 {
                // A cluster near one corner makes small cells.
                [100.0 + 25.0 * next(), 5.0 + 20.0 * next()]
            } else {
                [140.0 * next(), 110.0 * next()]
            }
        })
        .collect();
    let mut b = SceneBuilder::new(bounds)
        .title("44 regions")
        .axes("x1", "x2")
        .outline(vec![[0.0, 0.0], [140.0, 0.0], [140.0, 110.0], [0.0, 110.0]]);
    for (k, s) in sites.iter().enumerate() {
        let rows: Vec<([f64; 2], f64)> = sites
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, t)| {
                let a = [t[0] - s[0], t[1] - s[1]];
                (a, (a[0] * (t[0] + s[0]) + a[1] * (t[1] + s[1])) / 2.0)
            })
            .collect();
        let poly = halfplane_polygon(&rows, bounds);
        let label = format!("{{{}, {}, {}}}", k % 7, k % 11 + 7, k + 20);
        b = b.cell(k, poly, label, Some(k as f64));
    }
    b.build()
}

#[test]
fn a_crowded_partition_labels_what_fits_and_lists_the_rest() {
    let scene = voronoi_scene(44);
    let k = scene.cells.len();
    assert_eq!(k, 44);
    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    assert_eq!(svg.matches(r#"class="region""#).count(), k);
    // Every region's label is drawn (on one line or broken after commas,
    // inside the region or on a leader line), or the region is counted as
    // not labelled in the legend.
    let drawn = scene
        .cells
        .iter()
        .filter(|c| {
            (1..=4).any(|k| {
                break_lines(&c.label, k)
                    .is_some_and(|lines| lines.iter().all(|l| has_text(&svg, l)))
            })
        })
        .count();
    let listed = svg
        .split("not labelled (no room): ")
        .nth(1)
        .map_or(0, |rest| {
            rest.split("</text>")
                .next()
                .unwrap_or("")
                .split(',')
                .count()
        });
    assert!(drawn >= k * 3 / 4, "{drawn} of {k} labels drawn");
    assert_eq!(drawn + listed, k, "{drawn} drawn, {listed} listed");
    let dir = out_dir();
    std::fs::write(dir.join("crowded.svg"), &svg).unwrap();
    render_png(
        &scene,
        &PlotOptions::default(),
        dir.join("crowded.png"),
        1200,
        900,
    )
    .unwrap();
}

#[test]
fn brute_force_ppopt_partition() {
    let file = read_problem("ppopt-gen-x4-t2-m10-s1.json");
    let mut bf = BruteForce::new(&file.problem);
    bf.sample(60, 60);
    let scene = bf_relabel(bf.scene("ppopt-gen-x4-t2-m10-s1 (brute force)"), &bf);
    let k = scene.cells.len();
    assert!(k >= 10, "{k} regions");
    let svg = render_svg(&scene, &PlotOptions::default()).unwrap();
    assert_eq!(svg.matches(r#"class="region""#).count(), k);
    render_png(
        &scene,
        &PlotOptions::default(),
        out_dir().join("ppopt-gen-x4.png"),
        1200,
        900,
    )
    .unwrap();
}
