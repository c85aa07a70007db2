//! # empc-testkit: what the workspace's tests share
//!
//! A dev-dependency only. One place for the scaffolding that the tests of
//! every crate need: the shared problem files beside the repository
//! (`../shared`), the `empc` binary runner, the closed-form "clip" problem,
//! per-test scratch directories and seeded randomness.
//!
//! | item | use |
//! |---|---|
//! | [`shared_files`], [`shared_path`], [`read_shared`] | the files of `../shared/{problems,problems-large,sequences}` |
//! | [`run`], [`empc!`], [`Run`] | run the `empc` binary, capture exit code, stdout, stderr |
//! | [`clip_problem`] | mpqp-v1 JSON whose partition is known in closed form |
//! | [`scratch_dir`], [`write_file`] | a fresh directory per test and process, a text file in it |
//! | [`rng`], [`uniform_matrix`] | seeded ChaCha randomness instead of ad-hoc LCGs and splitmix64 copies: `rng(seed).random::<f64>()` is uniform in [0, 1) |

use std::path::{Path, PathBuf};
use std::process::Command;

use empc::{MpqpFile, Tolerances};
pub use rand::Rng;
use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng;

/// The shared data folder beside the repository (`../shared`).
pub fn shared_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared")
}

/// The `.json` files of a shared folder (`"problems"`, `"problems-large"`,
/// `"sequences"`), sorted by name.
pub fn shared_files(dir: &str) -> Vec<PathBuf> {
    let root = shared_root().join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

/// The path of one shared file, e.g. `shared_path("problems", "traffic2d-N3.json")`.
pub fn shared_path(dir: &str, name: &str) -> PathBuf {
    shared_root().join(dir).join(name)
}

/// One shared file, read and validated with the default tolerances.
pub fn read_shared(dir: &str, name: &str) -> MpqpFile {
    let path = shared_path(dir, name);
    MpqpFile::read(&path, &Tolerances::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// What a run of the binary gave.
#[derive(Debug, Clone)]
pub struct Run {
    /// The exit code (-1 when killed by a signal).
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// Panics with stderr unless the run exited 0.
    pub fn ok(self) -> Self {
        assert_eq!(self.code, 0, "exit {}:\n{}", self.code, self.stderr);
        self
    }

    /// An exit code of 0, 1 or 2 and no panic message: neither a panic
    /// (exit 101) nor death by a signal (an abort).
    pub fn ended_cleanly(&self) -> bool {
        (0..=2).contains(&self.code) && !self.stderr.contains("panicked")
    }
}

/// Runs a binary with arguments and captures its outcome. Use [`empc!`] in
/// the CLI's tests, which knows where cargo put the binary.
pub fn run<S: AsRef<std::ffi::OsStr>>(binary: &str, args: &[S]) -> Run {
    let out = Command::new(binary)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{binary}: {e}"));
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// `empc!(&["info", path])`: runs the `empc` binary of this build (only in
/// the tests of the crate that builds it, where cargo sets
/// `CARGO_BIN_EXE_empc`).
#[macro_export]
macro_rules! empc {
    ($args:expr) => {
        $crate::run(env!("CARGO_BIN_EXE_empc"), $args)
    };
}

/// min 1/2 |z|^2 - theta'z s.t. z <= 1 componentwise, theta in [-3, 3]^2:
/// z = min(theta, 1), four regions, the quadrants around (1, 1).
pub fn clip_problem() -> serde_json::Value {
    serde_json::json!({
        "format": "mpqp-v1",
        "name": "clip",
        "description": "z = min(theta, 1) componentwise",
        "H": [[1.0, 0.0], [0.0, 1.0]],
        "f": [0.0, 0.0],
        "F": [[-1.0, 0.0], [0.0, -1.0]],
        "G": [[1.0, 0.0], [0.0, 1.0]],
        "w": [1.0, 1.0],
        "S": [[0.0, 0.0], [0.0, 0.0]],
        "theta_A": [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
        "theta_b": [3.0, 3.0, 3.0, 3.0]
    })
}

/// A fresh, empty directory for one test of this process under the system's
/// temporary directory.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("empc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    path
}

/// The proptest configuration of the workspace's property tests: `cases`
/// cases from the fixed seed `seed` (the same cases on every run and
/// machine), and a failure found once is written beside the test file
/// (`proptest-regressions/`, to be committed) and replayed first on every
/// later run.
pub fn proptest_config(cases: u32, seed: u64) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
            "proptest-regressions",
        ))),
        ..Config::default()
    }
}

/// Seeded randomness for tests and benches (`rng.random::<f64>()` is
/// uniform in [0, 1), `rng.random_range(a..b)` in [a, b)).
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `count` seeded points uniform in the box `[lo, hi]` widened by
/// `widen` times its width on each side (0.2: a fifth), so that some lie
/// outside the set the box was taken from.
pub fn widened_box_points(
    lo: &[f64],
    hi: &[f64],
    widen: f64,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<f64>> {
    (0..count)
        .map(|_| {
            lo.iter()
                .zip(hi)
                .map(|(&l, &h)| {
                    let width = h - l;
                    l - widen * width + (1.0 + 2.0 * widen) * width * rng.random::<f64>()
                })
                .collect()
        })
        .collect()
}

/// A rows x cols matrix, row-major, entries uniform in [-1, 1).
pub fn uniform_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> Vec<Vec<f64>> {
    (0..rows)
        .map(|_| (0..cols).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect()
}
