//! Progress: an indicatif bar on a terminal (stage, step, simulated time, steps/s, ETA), plain
//! log lines every few seconds otherwise, nothing with `--quiet`.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

pub struct Progress {
    quiet: bool,
    tty: bool,
    bar: Option<ProgressBar>,
    stage: String,
    max: u64,
    started: Instant,
    last_line: Instant,
    /// The stage's step at the first update (non-zero after a resume): rates count from it.
    first_step: Option<u64>,
}

impl Progress {
    pub fn new(quiet: bool) -> Progress {
        Progress {
            quiet,
            tty: std::io::stderr().is_terminal(),
            bar: None,
            stage: String::new(),
            max: 0,
            started: Instant::now(),
            last_line: Instant::now(),
            first_step: None,
        }
    }

    pub fn start_stage(&mut self, name: &str, max_steps: u64) {
        self.stage = name.to_string();
        self.max = max_steps;
        self.started = Instant::now();
        self.last_line = Instant::now();
        self.first_step = None;
        if self.quiet {
            return;
        }
        if self.tty {
            let bar = ProgressBar::new(if max_steps == u64::MAX { 0 } else { max_steps });
            bar.set_style(
                ProgressStyle::with_template(
                    "{prefix:>10} [{bar:30}] {pos}/{len} steps  {msg}  {per_sec}  ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_prefix(name.to_string());
            self.bar = Some(bar);
        } else {
            eprintln!("stage {name}: started");
        }
    }

    /// Called every step; cheap unless something is shown.
    pub fn update(&mut self, step: u64, time: f64, growth: Option<f64>) {
        if self.quiet || !step.is_multiple_of(256) {
            return;
        }
        let first = *self.first_step.get_or_insert(step);
        if let Some(b) = &self.bar {
            b.set_position(step);
            if step == first {
                b.reset_eta(); // resumed: the steps before do not count for the rate
            }
            b.set_message(match growth {
                Some(g) => format!("t = {time:.4e} s, size {:.1} %", 100.0 * g),
                None => format!("t = {time:.4e} s"),
            });
        } else if self.last_line.elapsed() > Duration::from_secs(5) {
            self.last_line = Instant::now();
            let rate = (step - first) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            let size = growth.map_or(String::new(), |g| {
                format!(", particle size {:.1} %", 100.0 * g)
            });
            eprintln!(
                "stage {}: step {step}, t = {time:.4e} s, {rate:.0} steps/s{size}",
                self.stage
            );
        }
    }

    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }

    pub fn line(&self, text: &str) {
        if !self.quiet {
            eprintln!("{text}");
        }
    }
}
