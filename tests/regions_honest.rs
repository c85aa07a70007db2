//! The explorer on badly scaled copies of the shared problems: rows of
//! `[G w S]` multiplied by 1e6, by 1e-6, or every other row by 1e6, and
//! parameters multiplied by 1e3 or 1e-3, give the same partition as the original (same count, same
//! active sets in the same order, primal laws equal, multipliers scaled back
//! to the user's rows); a rotated H with an eigenvalue of 1e-12 is rejected
//! as inaccurate; an incomplete exploration says so and names its facets.

use empc::{MpqpData, MpqpFile, Tolerances};
use empc_regions::precondition::ParameterMap;
use empc_regions::{explore_file, ExploreOptions, Partition, RegionsError};
use nalgebra::{DMatrix, DVector};

fn shared(name: &str) -> MpqpFile {
    empc_testkit::read_shared("problems", &format!("{name}.json"))
}

fn explore(file: &MpqpFile) -> Result<Partition, RegionsError> {
    explore_file(file, &ExploreOptions::default(), &mut |_| {})
}

/// The file with row i of `[G w S]` multiplied by `factor(i)`.
fn rows_scaled(file: &MpqpFile, factor: impl Fn(usize) -> f64) -> MpqpFile {
    let mut data: MpqpData = file.problem.data().clone();
    for i in 0..data.g.nrows() {
        let c = factor(i);
        data.g.row_mut(i).scale_mut(c);
        data.s_theta.row_mut(i).scale_mut(c);
        data.w[i] *= c;
    }
    let qp = empc::Mpqp::new(data, &Tolerances::default()).expect("a valid scaled copy");
    MpqpFile::new(file.name.clone(), "rows scaled", qp)
}

/// Same regions: count, active sets, primal laws; multipliers of row i
/// divided by the row's factor.
fn assert_same(original: &Partition, scaled: &Partition, factor: impl Fn(usize) -> f64) {
    let name = &original.problem.name;
    assert!(
        scaled.incomplete.is_none(),
        "{name}: {:?}",
        scaled.incomplete
    );
    assert_eq!(original.regions.len(), scaled.regions.len(), "{name}");
    for (a, b) in original.regions.iter().zip(&scaled.regions) {
        assert_eq!(a.active_set, b.active_set, "{name}: region {}", a.id);
        let gain_scale = 1.0_f64.max(a.law.gain.amax()).max(a.law.offset.amax());
        let gain_gap = (&a.law.gain - &b.law.gain)
            .amax()
            .max((&a.law.offset - &b.law.offset).amax());
        assert!(
            gain_gap <= 1e-7 * gain_scale,
            "{name}: region {} primal law off by {gain_gap:e}",
            a.id
        );
        for (k, &row) in a.active_set.rows().iter().enumerate() {
            let c = factor(row);
            let want = a.law.dual_gain.row(k) / c;
            let scale = 1.0_f64
                .max(want.amax())
                .max((a.law.dual_offset[k] / c).abs());
            let gap = (b.law.dual_gain.row(k) - want)
                .amax()
                .max((b.law.dual_offset[k] - a.law.dual_offset[k] / c).abs());
            assert!(
                gap <= 1e-7 * scale,
                "{name}: region {} multiplier of row {row} off by {gap:e}",
                a.id
            );
        }
    }
}

#[test]
fn traffic2d_n3_rows_times_1e6_give_all_nine_regions() {
    // Before preconditioning: 7 of 9 regions, 2 unresolved facets, exit 0.
    let file = shared("traffic2d-N3");
    let original = explore(&file).unwrap();
    assert_eq!(original.regions.len(), 9);
    for factor in [1e6, 1e-6] {
        let scaled = explore(&rows_scaled(&file, |_| factor)).unwrap();
        assert_same(&original, &scaled, |_| factor);
    }
}

/// The file with parameter theta' = `factor` theta: F, S and theta_A
/// divided by the factor.
fn parameters_scaled(file: &MpqpFile, factor: f64) -> MpqpFile {
    let mut data: MpqpData = file.problem.data().clone();
    data.f_theta /= factor;
    data.s_theta /= factor;
    data.theta_a /= factor;
    let qp = empc::Mpqp::new(data, &Tolerances::default()).expect("a valid scaled copy");
    MpqpFile::new(file.name.clone(), "parameters scaled", qp)
}

/// Same partition up to the parameter map theta' = `factor` theta: equal
/// counts, and at each original region's Chebyshev center (mapped) the copy
/// has a region with the same primal law (a degenerate region may be found
/// under another active set with the same law, as on traffic2d-P0-N3).
fn assert_same_in_scaled_parameters(original: &Partition, scaled: &Partition, factor: f64) {
    let name = &original.problem.name;
    let tol = Tolerances::default();
    assert!(scaled.incomplete.is_none(), "{name} x{factor:e}");
    assert_eq!(
        original.regions.len(),
        scaled.regions.len(),
        "{name}: parameters x{factor:e}"
    );
    for a in &original.regions {
        let theta = &a.chebyshev_center * factor;
        let id = scaled
            .locate_linear(&theta, &tol)
            .unwrap_or_else(|| panic!("{name} x{factor:e}: region {}'s center in no region", a.id));
        let b = &scaled.regions[id];
        // z = K theta + k = (K / factor) theta' + k.
        let size = 1.0_f64.max(a.law.gain.amax()).max(a.law.offset.amax());
        let gap = (&a.law.gain - &b.law.gain * factor)
            .amax()
            .max((&a.law.offset - &b.law.offset).amax());
        assert!(
            gap <= 1e-7 * size,
            "{name} x{factor:e}: region {} law off by {gap:e} (copy's region {id})",
            a.id
        );
    }
}

/// Every shared problem: rows of [G w S] times 1e6 and 1e-6, parameters
/// times 1e3 and 1e-3. Before the parameter box was scaled, the copy of
/// ppopt-gen-x6 with parameters x1e-3 gave 358 of 367 regions with exit 0
/// (thin regions below the absolute thresholds were stepped over).
#[test]
fn scaled_copies_of_every_shared_problem_give_the_same_regions() {
    for path in empc_testkit::shared_files("problems") {
        let file = MpqpFile::read(&path, &Tolerances::default()).unwrap();
        let original = explore(&file).unwrap();
        for factor in [1e6, 1e-6] {
            let scaled = explore(&rows_scaled(&file, |_| factor))
                .unwrap_or_else(|e| panic!("{}: rows x{factor:e}: {e}", file.name));
            assert_same_in_scaled_parameters(&original, &scaled, 1.0);
        }
        for factor in [1e3, 1e-3] {
            let scaled = explore(&parameters_scaled(&file, factor))
                .unwrap_or_else(|e| panic!("{}: parameters x{factor:e}: {e}", file.name));
            assert_same_in_scaled_parameters(&original, &scaled, factor);
        }
    }
}

/// A shifted, anisotropic box: theta' = c + d .* theta with c = (1000, 0)
/// and d = (0.5, 1e-3) takes the clip problem's box [-1, 1]^2 to
/// [999.5, 1000.5] x [-1e-3, 1e-3], so the explorer shifts the first
/// coordinate and scales the two differently (a Chebyshev LP per region on
/// the way back). Same regions, and the same z at corresponding points.
#[test]
fn a_shifted_anisotropic_parameter_box_gives_the_same_regions() {
    let file = clip();
    let (c, d) = ([1000.0, 0.0], [0.5, 1e-3]);
    let mut data: MpqpData = file.problem.data().clone();
    // theta = D^-1 (theta' - c): F' = F D^-1, f' = f - F' c, and so on.
    for j in 0..2 {
        data.f_theta.column_mut(j).scale_mut(1.0 / d[j]);
        data.s_theta.column_mut(j).scale_mut(1.0 / d[j]);
        data.theta_a.column_mut(j).scale_mut(1.0 / d[j]);
    }
    let shift = DVector::from_row_slice(&c);
    data.f -= &data.f_theta * &shift;
    data.w -= &data.s_theta * &shift;
    data.theta_b += &data.theta_a * &shift;
    let copy = MpqpFile::new(
        "clip-shifted",
        "",
        empc::Mpqp::new(data, &Tolerances::default()).unwrap(),
    );
    let tol = Tolerances::default();
    let map = empc_regions::precondition::ParameterMap::of_parameter_set(&copy.problem, &tol)
        .expect("a shifted, anisotropic box is mapped");
    assert!(
        map.center[0] != 0.0 && map.scale[0] != map.scale[1],
        "{map:?}"
    );
    let original = explore(&file).unwrap();
    let scaled = explore(&copy).unwrap();
    assert_eq!(original.regions.len(), scaled.regions.len());
    for a in &original.regions {
        let theta = DVector::from_fn(2, |j, _| c[j] + d[j] * a.chebyshev_center[j]);
        let id = scaled
            .locate_linear(&theta, &tol)
            .unwrap_or_else(|| panic!("region {}'s center in no region of the copy", a.id));
        let b = &scaled.regions[id];
        let gap = (a.law.primal(&a.chebyshev_center) - b.law.primal(&theta)).amax();
        assert!(gap <= 1e-9, "region {}: z differs by {gap:e}", a.id);
        // The copy's ball lies in its region, in the copy's coordinates.
        assert!(
            b.polytope.interior_distance(&b.chebyshev_center) >= b.chebyshev_radius * (1.0 - 1e-6)
        );
        assert!(b.chebyshev_radius > 0.0);
    }
}

#[test]
fn every_other_row_times_1e6_is_no_dependent_row_failure() {
    // Before: "QP solve failed ... (degenerate cycling or dependent equality
    // rows)" on traffic2d-N3, which has no equality rows.
    let factor = |i: usize| if i.is_multiple_of(2) { 1e6 } else { 1.0 };
    for name in ["traffic2d-N3", "rand4x2-s4-N2", "ppopt-gen-x4-t2-m10-s1"] {
        let file = shared(name);
        let original = explore(&file).unwrap();
        let scaled = explore(&rows_scaled(&file, factor)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same(&original, &scaled, factor);
    }
}

#[test]
fn ill_conditioned_h_is_rejected_with_the_reason() {
    // A rotated H with eigenvalues 1 and 1e-12 (accepted as positive
    // definite): before, 2 regions with 4 unresolved facets and exit 0.
    let (c, s) = (0.6_f64, 0.8_f64);
    let rotation = DMatrix::from_row_slice(2, 2, &[c, -s, s, c]);
    let h = &rotation
        * DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1e-12]))
        * rotation.transpose();
    let h = (&h + h.transpose()) * 0.5;
    let data = MpqpData {
        h,
        f: DVector::zeros(2),
        f_theta: -DMatrix::identity(2, 2),
        g: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
        w: DVector::from_vec(vec![1.0, 1.0]),
        s_theta: DMatrix::zeros(2, 2),
        equalities: vec![],
        theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., -1., 0., 0., 1., 0., -1.]),
        theta_b: DVector::from_vec(vec![3.0; 4]),
    };
    let qp = empc::Mpqp::new(data, &Tolerances::default()).expect("H is positive definite");
    let file = MpqpFile::new("rotated", "cond 1e12", qp);
    match explore(&file) {
        Err(RegionsError::Inaccurate { field, reason }) => {
            assert_eq!(field, "H");
            assert!(reason.contains("condition number"), "{reason}");
        }
        other => panic!("expected an Inaccurate error, got {other:?}"),
    }
}

/// z = min(theta, 0.99) componentwise on [-1, 1]^2: four quadrant
/// regions, of Chebyshev radii 0.995, 0.005, 0.005 and 0.005.
fn clip() -> MpqpFile {
    let data = MpqpData {
        h: DMatrix::identity(2, 2),
        f: DVector::zeros(2),
        f_theta: -DMatrix::identity(2, 2),
        g: DMatrix::identity(2, 2),
        w: DVector::from_vec(vec![0.99, 0.99]),
        s_theta: DMatrix::zeros(2, 2),
        equalities: vec![],
        theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., -1., 0., 0., 1., 0., -1.]),
        theta_b: DVector::from_vec(vec![1.0; 4]),
    };
    MpqpFile::new(
        "clip",
        "z = min(theta, 0.99)",
        empc::Mpqp::new(data, &Tolerances::default()).unwrap(),
    )
}

#[test]
fn an_incomplete_exploration_names_its_facets_and_round_trips() {
    // A minimum radius of 0.006: the probes beyond the facets of the
    // radius-0.995 region find the radius-0.005 regions, which do not count,
    // so those facets stay unresolved, and the partition says so.
    let file = clip();
    let mut options = ExploreOptions::default();
    // min_radius is measured in the explorer's scaled parameters (this
    // box, half-width 1, is scaled up to ~128): 0.006 in the user's units.
    let scale = ParameterMap::of_parameter_set(&file.problem, &options.tolerances)
        .map_or(1.0, |map| map.scale[0]);
    options.tolerances.min_radius = 0.006 / scale;
    let partition = explore_file(&file, &options, &mut |_| {}).unwrap();
    assert_eq!(partition.regions.len(), 1);
    let incomplete = partition
        .incomplete
        .as_ref()
        .expect("facets stay unresolved");
    assert_eq!(incomplete.unresolved.len(), 2);
    assert_eq!(
        incomplete.unresolved.len(),
        partition.stats.unresolved_facets
    );
    for u in &incomplete.unresolved {
        assert!(partition.regions[u.region].neighbors[u.row].is_none());
        assert_eq!(
            partition.regions[u.region].polytope.origins[u.row],
            u.origin
        );
    }
    assert!(partition
        .incomplete_warning()
        .unwrap()
        .contains("INCOMPLETE"));
    let back = Partition::from_json(&partition.to_json(), &Tolerances::default()).unwrap();
    assert_eq!(back.incomplete, partition.incomplete);
    // A complete partition carries no key and no warning.
    let complete = explore(&file).unwrap();
    assert_eq!(complete.regions.len(), 4);
    assert!(complete.incomplete.is_none() && complete.incomplete_warning().is_none());
    assert!(complete.to_value().get("incomplete").is_none());
    // An entry naming a facet row that does not exist is rejected by name.
    let mut value = partition.to_value();
    value["incomplete"]["unresolved"][0]["row"] = serde_json::json!(999);
    match Partition::from_json(&value.to_string(), &Tolerances::default()) {
        Err(RegionsError::Format { field, .. }) => assert_eq!(field, "incomplete.unresolved"),
        other => panic!("expected a format error, got {other:?}"),
    }
}

#[test]
fn the_streamed_file_reads_back_equal() {
    let file = shared("rand4x2-s4-N2");
    let partition = explore(&file).unwrap();
    let path = std::env::temp_dir().join(format!("empc-honest-{}.json", std::process::id()));
    partition.write(&path).unwrap();
    let back = Partition::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(back.regions, partition.regions);
    assert_eq!(back.stats, partition.stats);
}
