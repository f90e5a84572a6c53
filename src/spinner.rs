//! A line on the terminal while a computation with no count runs (the proofs of
//! `verify certificate`, the bisections of `sweep rmin`, `reproduce`): what it
//! is doing and for how long. Drawn on stderr only when stderr is a terminal, and
//! cleared when dropped, so piped output and the tests see nothing.

/// The spinner: shown from `start` until dropped.
pub struct Spinner(indicatif::ProgressBar);

impl Spinner {
    /// Shows `what` (`proving the obligations`) with a spinner and the elapsed time.
    pub fn start(what: &str) -> Self {
        let bar =
            indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
        bar.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed_precise}")
                .expect("a valid template"),
        );
        bar.set_message(what.to_owned());
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
        Self(bar)
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}
