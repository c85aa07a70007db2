//! Every shared problem and sequence file loads and validates.

use empc::{MpqpFile, Tolerances};

use empc_testkit::shared_files as shared;

#[test]
fn every_shared_problem_loads() {
    let tol = Tolerances::default();
    let files = shared("problems");
    assert!(
        files.len() >= 16,
        "expected the shared problems, found {}",
        files.len()
    );
    for path in files {
        let file =
            MpqpFile::read(&path, &tol).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(file.problem.n() > 0);
        assert!(
            file.warnings.is_empty(),
            "{}: {:?}",
            path.display(),
            file.warnings
        );
    }
}

#[test]
fn every_shared_sequence_loads_with_thetas() {
    let tol = Tolerances::default();
    for path in shared("sequences") {
        let file =
            MpqpFile::read(&path, &tol).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let thetas = file.thetas.as_ref().expect("sequence files have thetas");
        assert!(!thetas.is_empty());
        assert_eq!(file.z_ref.as_ref().map(|z| z.len()), Some(thetas.len()));
    }
}
