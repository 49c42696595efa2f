//! A spinner on a terminal while an SDP is solved: its size when it starts,
//! then the solver's iteration, so a long solve is visibly alive.

use indicatif::{ProgressBar, ProgressStyle};
use rasp_sos::{Progress, ProgressEvent};
use std::io::IsTerminal;
use std::sync::{Arc, Mutex};

/// The current spinner; cleared from the terminal when the callback is dropped.
struct Spinner(Mutex<Option<ProgressBar>>);

impl Drop for Spinner {
    fn drop(&mut self) {
        if let Ok(mut b) = self.0.lock()
            && let Some(b) = b.take()
        {
            b.finish_and_clear();
        }
    }
}

/// A progress callback drawing a spinner on stderr, or `None` off a terminal.
pub fn sdp_spinner() -> Option<Progress> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let spinner = Spinner(Mutex::new(None));
    Some(Progress(Arc::new(move |event| {
        let Ok(mut bar) = spinner.0.lock() else {
            return;
        };
        match event {
            ProgressEvent::Started(size) => {
                if let Some(old) = bar.take() {
                    old.finish_and_clear();
                }
                let b = ProgressBar::new_spinner();
                b.set_style(
                    ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                );
                b.set_message(format!("solving {size}"));
                b.enable_steady_tick(std::time::Duration::from_millis(200));
                *bar = Some(b);
            }
            ProgressEvent::Iteration(k) => {
                if let Some(b) = bar.as_ref() {
                    let msg = b.message();
                    let head = msg.split(" - iteration").next().unwrap_or("").to_string();
                    b.set_message(format!("{head} - iteration {k}"));
                }
            }
        }
    })))
}
