//! Progress of long jobs, on stderr, the same for every command.
//!
//! On a terminal an indicatif bar (a spinner when the total is unknown); in
//! a pipe or a CI log one plain line every few seconds, nothing at all for
//! jobs that end within the first interval. Stdout stays the command's
//! result. The handle is `Clone + Send + Sync`, so rayon workers can report.
//! In the plain mode a heartbeat thread writes the line even while the job
//! is inside one long call that reports nothing (an LP, a factorization).
//!
//! ```ignore
//! let progress = Progress::new("verify", Some(traces.len() as u64));
//! progress.inc(1);                      // one unit done
//! progress.message("partition checks"); // what is running now
//! progress.finish();
//! ```

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// Seconds between two plain lines when stderr is not a terminal.
const LINE_INTERVAL: Duration = Duration::from_secs(5);

/// The environment variable that sets the plain lines' interval in seconds
/// (a CI log that wants more or fewer lines).
pub const INTERVAL_VARIABLE: &str = "EMPC_PROGRESS_SECONDS";

/// The interval between two plain lines: `EMPC_PROGRESS_SECONDS` when it is
/// a number of seconds in [0, 86400], else 5 s (a bad value is named on
/// stderr once, not fatal: progress must never stop a job).
pub fn line_interval() -> Duration {
    let Ok(text) = std::env::var(INTERVAL_VARIABLE) else {
        return LINE_INTERVAL;
    };
    match parse_interval(&text) {
        Some(interval) => interval,
        None => {
            eprintln!(
                "empc: warning: {INTERVAL_VARIABLE}={text:?} is not a number of seconds \
                 from 0 to 86400; progress lines come every {} s",
                LINE_INTERVAL.as_secs()
            );
            LINE_INTERVAL
        }
    }
}

fn parse_interval(text: &str) -> Option<Duration> {
    let seconds: f64 = text.trim().parse().ok()?;
    (0.0..=86_400.0)
        .contains(&seconds)
        .then(|| Duration::from_secs_f64(seconds))
}

/// A progress reporter; see the module docs.
#[derive(Clone)]
pub struct Progress {
    inner: Arc<Inner>,
}

struct Inner {
    label: String,
    total: Option<u64>,
    started: Instant,
    bar: Option<ProgressBar>,
    plain: Mutex<Plain>,
    finished: AtomicBool,
}

/// The state of the plain-line mode.
struct Plain {
    done: u64,
    message: String,
    last_line: Instant,
    interval: Duration,
    sink: Option<Box<dyn Write + Send>>,
}

impl Progress {
    /// A reporter for a job of `total` units (None: unknown).
    pub fn new(label: &str, total: Option<u64>) -> Self {
        if std::io::stderr().is_terminal() {
            let bar = match total {
                Some(t) => ProgressBar::new(t).with_style(
                    ProgressStyle::with_template(
                        "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                ),
                None => ProgressBar::new_spinner().with_style(
                    ProgressStyle::with_template("{spinner} {prefix}: {msg} ({elapsed})")
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                ),
            };
            bar.set_prefix(label.to_string());
            bar.enable_steady_tick(Duration::from_millis(200));
            Self::build(label, total, Some(bar), LINE_INTERVAL, None)
        } else {
            Self::build(
                label,
                total,
                None,
                line_interval(),
                Some(Box::new(std::io::stderr())),
            )
        }
    }

    /// Plain lines into `sink` every `interval` (for tests).
    #[cfg(test)]
    fn to_sink(
        label: &str,
        total: Option<u64>,
        interval: Duration,
        sink: Box<dyn Write + Send>,
    ) -> Self {
        Self::build(label, total, None, interval, Some(sink))
    }

    fn build(
        label: &str,
        total: Option<u64>,
        bar: Option<ProgressBar>,
        interval: Duration,
        sink: Option<Box<dyn Write + Send>>,
    ) -> Self {
        let now = Instant::now();
        let plain_mode = sink.is_some();
        let inner = Arc::new(Inner {
            label: label.to_string(),
            total,
            started: now,
            bar,
            plain: Mutex::new(Plain {
                done: 0,
                message: String::new(),
                last_line: now,
                interval,
                sink,
            }),
            finished: AtomicBool::new(false),
        });
        if plain_mode {
            heartbeat(Arc::downgrade(&inner), interval);
        }
        Self { inner }
    }

    /// `n` more units done.
    pub fn inc(&self, n: u64) {
        if let Some(bar) = &self.inner.bar {
            bar.inc(n);
            return;
        }
        self.inner.update(|p| p.done += n);
    }

    /// What is running now (a stage, a count).
    pub fn message(&self, message: impl Into<String>) {
        let message = message.into();
        if let Some(bar) = &self.inner.bar {
            bar.set_message(message);
            return;
        }
        self.inner.update(|p| p.message = message);
    }

    /// Clears the bar; the plain mode says nothing more.
    pub fn finish(&self) {
        self.inner.finished.store(true, Ordering::Relaxed);
        // Wait out a line being written: none comes after finish returns.
        drop(self.inner.plain.lock());
        if let Some(bar) = &self.inner.bar {
            bar.finish_and_clear();
        }
    }
}

/// Writes the plain line every `interval` until the job finishes or every
/// handle is gone (the thread holds only a weak reference).
fn heartbeat(inner: Weak<Inner>, interval: Duration) {
    let nap = interval.clamp(Duration::from_millis(10), Duration::from_secs(1));
    std::thread::spawn(move || loop {
        std::thread::sleep(nap);
        let Some(inner) = inner.upgrade() else {
            return;
        };
        if inner.finished.load(Ordering::Relaxed) {
            return;
        }
        inner.update(|_| ());
    });
}

impl Inner {
    fn update(&self, change: impl FnOnce(&mut Plain)) {
        let Ok(mut plain) = self.plain.lock() else {
            return;
        };
        if self.finished.load(Ordering::Relaxed) {
            return;
        }
        change(&mut plain);
        let now = Instant::now();
        if now.duration_since(plain.last_line) < plain.interval {
            return;
        }
        plain.last_line = now;
        let line = self.line(&plain, now);
        if let Some(sink) = plain.sink.as_mut() {
            // A closed stderr must not end the job.
            let _ = writeln!(sink, "{line}");
        }
    }

    fn line(&self, plain: &Plain, now: Instant) -> String {
        let mut line = format!("{}:", self.label);
        match self.total {
            Some(t) => line.push_str(&format!(" {}/{t}", plain.done)),
            None if plain.done > 0 => line.push_str(&format!(" {}", plain.done)),
            None => {}
        }
        if !plain.message.is_empty() {
            line.push(' ');
            line.push_str(&plain.message);
        }
        line.push_str(&format!(
            " ({:.0} s)",
            now.duration_since(self.started).as_secs_f64()
        ));
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sink the test can read back.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn intervals_parse_from_seconds() {
        assert_eq!(parse_interval("0"), Some(Duration::ZERO));
        assert_eq!(parse_interval(" 2.5 "), Some(Duration::from_millis(2500)));
        for bad in ["", "-1", "NaN", "inf", "1e9", "5s"] {
            assert_eq!(parse_interval(bad), None, "{bad}");
        }
    }

    #[test]
    fn plain_lines_name_the_job_and_its_count() {
        let sink = Shared::default();
        let progress = Progress::to_sink("verify", Some(4), Duration::ZERO, Box::new(sink.clone()));
        progress.message("traces");
        progress.inc(3);
        progress.finish();
        let text = String::from_utf8(sink.0.lock().unwrap().clone()).unwrap();
        let last = text.lines().last().unwrap();
        assert!(last.starts_with("verify: 3/4 traces ("), "{text}");
    }

    #[test]
    fn short_jobs_print_nothing() {
        let sink = Shared::default();
        let progress = Progress::to_sink(
            "paper",
            None,
            Duration::from_secs(3600),
            Box::new(sink.clone()),
        );
        progress.message("stage 1");
        progress.inc(1);
        assert!(sink.0.lock().unwrap().is_empty());
    }

    #[test]
    fn a_job_inside_one_long_call_still_gets_its_line() {
        let sink = Shared::default();
        let progress = Progress::to_sink(
            "info",
            None,
            Duration::from_millis(20),
            Box::new(sink.clone()),
        );
        progress.message("feasible parameter set");
        // No update at all while "the LP runs": the heartbeat writes.
        std::thread::sleep(Duration::from_millis(400));
        let text = String::from_utf8(sink.0.lock().unwrap().clone()).unwrap();
        assert!(
            text.starts_with("info: feasible parameter set ("),
            "{text:?}"
        );
        progress.finish();
        let written = sink.0.lock().unwrap().len();
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(sink.0.lock().unwrap().len(), written, "lines after finish");
    }
}
